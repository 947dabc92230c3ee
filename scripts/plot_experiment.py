#!/usr/bin/python3
"""Figures of an `iaplan experiment` output directory (the paper's Figs. 14-21 and the distribution of the
minimum distance).

Usage:
  /usr/bin/python3 scripts/plot_experiment.py EXPERIMENT_DIR [--episodes N,M,...] [--variants a,b]
                                              [--instant auto|closest|T] [--safe-distance M] [--dpi N] [--out DIR]

For every chosen episode, four figures with one panel per variant side by side: (a) speed profiles of the
AV and the target HDV, (b) their paths in the road frame with the HDV's prediction at one replanning
instant, its 95 % error ellipses and the labels T_i / t_i every three sampling instants, (c) the change
rate of the heading angle, (d) the AV's yaw-rate / side-slip phase plane. Then the empirical distribution
function of the minimum distance per speed class and variant. Each PNG has a caption file (.txt) next to it
and figures/index.md lists them. Default episodes: for each speed class, the one in which the
`without_uncertainty` variant comes closest to the target once either vehicle has begun to change lanes
(ties: lowest index).
Errors in the input name the file and the column and exit with status 2.
"""

import argparse
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from iaplan_logs import (LATERAL_MOTION_M, InputError, Road, closest_approach, episode_entry,  # noqa: E402
                         lateral_motion_start, read_episode, read_json, read_metrics, read_predictions,
                         read_run_manifest, vehicle_track, with_road_frame)

PREDICTOR_STEP_S = 0.2  # [s] spacing of the predicted points (kPredictorStep_s)
HORIZON_POINTS = 25  # predicted points per instant (kHorizonPoints)
LABEL_EVERY = 3  # sampling instants between the labels T_i / t_i, as in the paper
AUTO_LEAD_S = 2.4  # [s] --instant auto: prediction made this long before the closest approach (mid-horizon)
AV_COLOUR = "tab:red"
HDV_COLOUR = "tab:blue"
VARIANT_COLOURS = ["tab:green", "tab:orange", "tab:purple", "tab:brown", "tab:pink", "tab:olive", "tab:cyan"]
PNG_METADATA = {"Software": None}  # no version string: equal input gives equal bytes


# ---- input ------------------------------------------------------------------------------------------------

class Experiment:
    """An experiment directory: metrics.csv, the manifest's scenarios and one run directory per
    (speed class, variant)."""

    def __init__(self, root):
        self.root = root
        manifest_path = os.path.join(root, "manifest.json")
        manifest = read_json(manifest_path)
        if manifest.get("format") != "iaplan-experiment":
            raise InputError(f"{manifest_path}: key 'format' is {manifest.get('format')!r}, expected "
                             f"'iaplan-experiment' (is {root} an `iaplan experiment` output?)")
        self.manifest = manifest
        self.metrics_path = os.path.join(root, "metrics.csv")
        self.metrics = read_metrics(self.metrics_path)
        self.variants = list(dict.fromkeys(self.metrics["variant"]))
        self.speed_classes = list(dict.fromkeys(self.metrics["speed_class"]))

    def run_dir(self, speed_class, variant):
        path = os.path.join(self.root, "runs", speed_class, variant)
        if not os.path.isdir(path):
            raise InputError(f"{path}: run directory not found (speed class '{speed_class}', variant '{variant}')")
        return path

    def speed_class_of(self, episode):
        rows = self.metrics[self.metrics["episode"] == episode]
        if rows.empty:
            raise InputError(f"{self.metrics_path}: column 'episode': no rows for episode {episode} (has "
                             f"{sorted(set(self.metrics['episode']))})")
        return rows["speed_class"].iloc[0]


class VariantEpisode:
    """One episode of one variant: the AV's and the target's tracks in the road frame and the prediction
    log (None when the variant logs no predictions, e.g. sumo_driver)."""

    def __init__(self, experiment, speed_class, variant, episode):
        self.variant = variant
        run_dir = experiment.run_dir(speed_class, variant)
        manifest = read_run_manifest(run_dir)
        entry = episode_entry(manifest, run_dir, episode)
        if entry.get("status") != "ok":
            raise InputError(f"{os.path.join(run_dir, 'manifest.json')}: episode {episode} has status "
                             f"{entry.get('status')!r} ({entry.get('reason', 'no reason given')})")
        self.name = entry["name"]
        self.road = Road(os.path.join(run_dir, "road.json"))
        self.episode_path = os.path.join(run_dir, "episodes", self.name + ".csv")
        table = read_episode(self.episode_path)
        self.av = self._with_road_frame(vehicle_track(table, "ego", self.episode_path))
        self.hdv = self._with_road_frame(vehicle_track(table, "target", self.episode_path))
        if (self.av["role"] != "AV").any():
            raise InputError(f"{self.episode_path}: column 'role': vehicle 'ego' is not the AV (mode hdv_hdv?)")
        self.background = [self._with_road_frame(vehicle_track(table, vid, self.episode_path))
                           for vid in sorted(set(table["vehicle_id"]) - {"ego", "target"})]
        self.prediction_path = os.path.join(run_dir, "predictions", self.name + ".csv")
        self.predictions = read_predictions(self.prediction_path) if os.path.isfile(self.prediction_path) else None
        if self.predictions is not None:
            self.predictions = self.predictions[self.predictions["hdv_id"] == "target"]
            if self.predictions.empty:
                self.predictions = None
        self.closest_approach = closest_approach(self.av, self.hdv, self.episode_path)
        self.lateral_start = lateral_motion_start(self.av, self.hdv)
        self.closest_approach_lateral = (closest_approach(self.av, self.hdv, self.episode_path, self.lateral_start)
                                         if self.lateral_start is not None else self.closest_approach)

    def _with_road_frame(self, track):
        return with_road_frame(track, self.road)


def position_at(track, time_s):
    """(s, d) of a track at time_s (linear interpolation; None outside the logged time)."""
    t = track["time_s"].to_numpy()
    if time_s < t[0] - 1e-9 or time_s > t[-1] + 1e-9:
        return None
    return float(np.interp(time_s, t, track["s_m"])), float(np.interp(time_s, t, track["d_m"]))


# ---- choices ----------------------------------------------------------------------------------------------

def default_episodes(experiment):
    """Per speed class, the episode in which `without_uncertainty` (else the first variant) comes closest to
    the target once either vehicle has begun to change lanes (from the episode logs; metrics.csv's
    min_distance_m also counts the first steps, where the encounter often places the two side by side in
    adjacent lanes). Ties go to the lowest index."""
    reference = "without_uncertainty" if "without_uncertainty" in experiment.variants else experiment.variants[0]
    chosen = []
    for speed_class in experiment.speed_classes:
        rows = experiment.metrics[(experiment.metrics["speed_class"] == speed_class)
                                  & (experiment.metrics["variant"] == reference)
                                  & (experiment.metrics["status"] == "ok")]
        scored = []
        for episode in sorted(rows["episode"]):
            ve = VariantEpisode(experiment, speed_class, reference, int(episode))
            scored.append((ve.closest_approach_lateral[1], int(episode)))
        if scored:
            chosen.append(min(scored)[1])
    return chosen, reference


def instant_instants(predictions):
    return sorted(set(predictions["time_s"]))


def closest_to_ellipses(ve):
    """The replanning instant whose error ellipses the AV's logged future comes closest to: the smallest
    normalised distance |(p_AV − c_k)| in units of ellipse k's semi-axes over the horizon steps k (≤ 1: the
    AV's centre was inside ellipse k). Instants without regions are skipped; None when none has regions."""
    regions = ve.predictions.dropna(subset=["semi_major_m"])
    if regions.empty:
        return None
    t = ve.av["time_s"].to_numpy()
    when = (regions["time_s"] + regions["horizon_s"]).to_numpy()
    av_s = np.interp(when, t, ve.av["s_m"])
    av_d = np.interp(when, t, ve.av["d_m"])
    ds = av_s - (regions["origin_s_m"] + regions["centre_s_m"]).to_numpy()
    dd = av_d - regions["centre_d_m"].to_numpy()
    angle = regions["angle_rad"].to_numpy()
    along = ds * np.cos(angle) + dd * np.sin(angle)
    across = -ds * np.sin(angle) + dd * np.cos(angle)
    a = np.maximum(regions["semi_major_m"].to_numpy(), 1e-9)
    b = np.maximum(regions["semi_minor_m"].to_numpy(), 1e-9)
    normalised = np.where(when <= t[-1] + 1e-9, np.hypot(along / a, across / b), np.inf)
    best = int(np.argmin(normalised))
    return float(regions["time_s"].iloc[best]), float(normalised[best])


def key_instant(ve, requested):
    """The replanning instant drawn in the trajectory panel, and why it was chosen. auto: the last instant at
    least AUTO_LEAD_S before the closest approach once either vehicle has begun to move sideways (so that
    the approach during the lane changes falls mid-horizon; vehicles side by side at the start are not of
    interest); closest: the instant whose ellipses the AV came closest to; a number: the nearest instant."""
    if ve.predictions is None:
        t_min = ve.closest_approach_lateral[0]
        t0 = max(float(ve.av["time_s"].iloc[0]), t_min - AUTO_LEAD_S) if requested in ("auto", "closest") \
            else float(requested)
        return round(t0, 2), "no prediction log (the labels T_i / t_i start at t0)"
    instants = instant_instants(ve.predictions)
    if requested == "closest":
        found = closest_to_ellipses(ve)
        if found is not None:
            return found[0], (f"the AV's logged future comes closest to these ellipses: {found[1]:.2f} "
                              f"semi-axes from a centre (< 1: inside)")
        requested = "auto"
    if requested == "auto":
        t_min, clearance = ve.closest_approach_lateral
        before = [t for t in instants if t <= t_min - AUTO_LEAD_S + 1e-9] or instants[:1]
        phase = (f"after the first sideways motion at {ve.lateral_start:.1f} s" if ve.lateral_start is not None
                 else "no vehicle moves sideways")
        return before[-1], (f"{t_min - before[-1]:.1f} s before the closest approach {phase} ({clearance:.2f} m at"
                            f" {t_min:.1f} s)")
    best = min(instants, key=lambda t: (abs(t - requested), t))
    return best, f"replanning instant nearest to --instant {requested:g} s"


# ---- drawing ----------------------------------------------------------------------------------------------

DPI = [110]  # --dpi


def save(fig, out_dir, stem, caption, index):
    png = os.path.join(out_dir, stem + ".png")
    fig.savefig(png, dpi=DPI[0], metadata=PNG_METADATA)
    plt.close(fig)
    with open(os.path.join(out_dir, stem + ".txt"), "w", encoding="utf-8") as f:
        f.write(caption.strip() + "\n")
    index.append((stem, caption.strip()))
    print(f"plot_experiment: wrote {png}", file=sys.stderr)


def heading_rate(track):
    """Change rate of the heading [rad/s] between consecutive rows, at the midpoints."""
    t = track["time_s"].to_numpy()
    h = np.unwrap(track["heading_rad"].to_numpy())
    return 0.5 * (t[1:] + t[:-1]), np.diff(h) / np.diff(t)


def speed(track):
    return np.hypot(track["vx_mps"].to_numpy(), track["vy_mps"].to_numpy())


def columns_figure(n, height=3.2):
    fig, axes = plt.subplots(1, n, figsize=(4.6 * n + 0.6, height), sharex=True, sharey=True, squeeze=False,
                             layout="constrained")
    return fig, axes[0]


def plot_speed(runs, title):
    fig, axes = columns_figure(len(runs))
    for ax, ve in zip(axes, runs):
        ax.plot(ve.av["time_s"], speed(ve.av), color=AV_COLOUR, label="AV")
        ax.plot(ve.hdv["time_s"], speed(ve.hdv), color=HDV_COLOUR, ls="--", label="target HDV")
        ax.set_title(ve.variant)
        ax.set_xlabel("time [s]")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("speed [m/s]")
    axes[0].legend(loc="best", fontsize=8)
    fig.suptitle(title, fontsize=10)
    return fig


def plot_heading_rate(runs, title):
    fig, axes = columns_figure(len(runs))
    for ax, ve in zip(axes, runs):
        t, r = heading_rate(ve.av)
        ax.plot(t, r, color=AV_COLOUR, label="AV")
        t, r = heading_rate(ve.hdv)
        ax.plot(t, r, color=HDV_COLOUR, ls="--", lw=1, label="target HDV")
        ax.axhline(0.0, color="0.6", lw=0.6)
        ax.set_title(ve.variant)
        ax.set_xlabel("time [s]")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("heading change rate [rad/s]")
    axes[0].legend(loc="best", fontsize=8)
    fig.suptitle(title, fontsize=10)
    return fig


def plot_phase_plane(runs, title):
    fig, axes = columns_figure(len(runs), height=3.6)
    for ax, ve in zip(axes, runs):
        beta = np.arctan2(ve.av["vy_mps"].to_numpy(), ve.av["vx_mps"].to_numpy())
        yaw = ve.av["yaw_rate_radps"].to_numpy()
        ax.plot(beta, yaw, color=AV_COLOUR, lw=1)
        points = ax.scatter(beta, yaw, c=ve.av["time_s"], cmap="viridis", s=6, zorder=3)
        ax.plot(beta[0], yaw[0], "ko", ms=4, zorder=4)
        ax.annotate("start", (beta[0], yaw[0]), textcoords="offset points", xytext=(4, 4), fontsize=7)
        ax.axhline(0.0, color="0.6", lw=0.6)
        ax.axvline(0.0, color="0.6", lw=0.6)
        ax.set_title(f"{ve.variant}: max |β| {np.max(np.abs(beta)):.4f} rad, max |r| {np.max(np.abs(yaw)):.3f}"
                     f" rad/s", fontsize=9)
        ax.set_xlabel("side-slip angle β = atan2(v_y, v_x) [rad]")
        ax.grid(alpha=0.3)
        ax.ticklabel_format(axis="x", style="sci", scilimits=(-2, 2))
    axes[0].set_ylabel("yaw rate r [rad/s]")
    fig.colorbar(points, ax=list(axes), label="time [s]", shrink=0.9)
    fig.suptitle(title, fontsize=10)
    return fig


def ellipse_points(centre_s, centre_d, semi_major, semi_minor, angle):
    theta = np.linspace(0.0, 2.0 * np.pi, 73)
    c, s = math.cos(angle), math.sin(angle)
    u = semi_major * np.cos(theta)
    v = semi_minor * np.sin(theta)
    return centre_s + c * u - s * v, centre_d + s * u + c * v


def box_points(s, d, heading, length, width):
    c, k = math.cos(heading), math.sin(heading)
    corners = np.array([[0.5, 0.5], [-0.5, 0.5], [-0.5, -0.5], [0.5, -0.5], [0.5, 0.5]]) * [length, width]
    return s + c * corners[:, 0] - k * corners[:, 1], d + k * corners[:, 0] + c * corners[:, 1]


def heading_at(track, time_s):
    return float(np.interp(time_s, track["time_s"], np.unwrap(track["heading_rad"].to_numpy())))


def plot_trajectories(runs, instants, title):
    """One row per variant: the road frame around the key instant."""
    n = len(runs)
    # The last row holds the legend (matplotlib 3.6 cannot place a figure legend outside constrained axes).
    fig, axes = plt.subplots(n + 1, 1, figsize=(11.0, 2.6 * n + 1.0), squeeze=False, layout="constrained",
                             gridspec_kw={"height_ratios": [1.0] * n + [0.14]})
    stretches = [draw_trajectory_panel(ax, ve, t0) for ax, ve, (t0, _) in zip(axes[:n, 0], runs, instants)]
    axes[n - 1, 0].set_xlabel("s along the road's reference line [m]")
    legend_ax = axes[n, 0]
    legend_ax.axis("off")
    handles, labels = {}, []
    for ax in axes[:n, 0]:
        for h, label in zip(*ax.get_legend_handles_labels()):
            if label not in handles:
                handles[label] = h
                labels.append(label)
    legend_ax.legend([handles[x] for x in labels], labels, loc="center", ncol=3, fontsize=8, frameon=False)
    fig.suptitle(title, fontsize=10)
    return fig, stretches


def view_window(ve, t0):
    """s range [m] of the trajectory panel: both vehicles from t0 to the end of the horizon and the
    prediction's points and ellipses."""
    end = t0 + HORIZON_POINTS * PREDICTOR_STEP_S
    s = [p[0] for track in (ve.av, ve.hdv) for t in np.linspace(t0, end, 11) for p in [position_at(track, t)] if p]
    if ve.predictions is not None:
        rows = ve.predictions[np.isclose(ve.predictions["time_s"], t0)]
        s += list(rows["origin_s_m"] + rows["pred_s_m"])
        regions = rows.dropna(subset=["semi_major_m"])
        s += list(regions["origin_s_m"] + regions["centre_s_m"] + regions["semi_major_m"])
    return min(s) - 6.0, max(s) + 4.0


def draw_trajectory_panel(ax, ve, t0):
    road = ve.road
    s_low, s_high = view_window(ve, t0)
    edges = road.lane_edges_d()
    d_low, d_high = edges[0] - 0.4, edges[-1] + 0.4
    for k, edge in enumerate(edges):
        outer = k in (0, len(edges) - 1)
        ax.axhline(edge, color="0.25" if outer else "0.55", lw=1.2 if outer else 0.8, ls="-" if outer else "--")
    for bg in ve.background:
        ax.plot(bg["s_m"], bg["d_m"], color="0.6", lw=0.8)
    ax.plot(ve.av["s_m"], ve.av["d_m"], color=AV_COLOUR, lw=1.6, label="AV (logged)")
    ax.plot(ve.hdv["s_m"], ve.hdv["d_m"], color=HDV_COLOUR, lw=1.6, label="target HDV (logged)")
    if ve.predictions is not None:
        draw_prediction(ax, ve, t0)
    draw_labels(ax, ve, t0, s_low, s_high)
    t_near = ve.closest_approach_lateral[0]
    for k, track in enumerate((ve.av, ve.hdv)):
        p = position_at(track, t_near)
        ax.plot(*p, "kx", ms=7, mew=1.5, zorder=5, label="closest approach (lane-change phase)" if k == 0 else None)
    ax.set_xlim(s_low, s_high)
    ax.set_ylim(d_low, d_high)
    # The road is long and narrow: the lateral axis is stretched by this factor relative to s.
    bbox = ax.get_window_extent()
    stretch = (bbox.height / (d_high - d_low)) / (bbox.width / (s_high - s_low))
    ax.set_ylabel(f"d, left of the\nreference line [m]\n(×{stretch:.1f} stretched)", fontsize=8)
    what = f"prediction at t0 = {t0:.1f} s" if ve.predictions is not None else f"no prediction log, t0 = {t0:.1f} s"
    t_min, clearance = ve.closest_approach
    t_lat, clearance_lat = ve.closest_approach_lateral
    near = f"closest approach {clearance:.2f} m at {t_min:.1f} s"
    if abs(t_lat - t_min) > 1e-9:
        near += f", during the lane changes {clearance_lat:.2f} m at {t_lat:.1f} s (×)"
    else:
        near += " (×)"
    ax.set_title(f"{ve.variant}: {what}; {near}", fontsize=9, loc="left")
    ax.grid(alpha=0.2)
    return stretch


def draw_prediction(ax, ve, t0):
    p = ve.predictions
    # Thin lines: the predicted paths at the other replanning instants (every 1 s).
    first = True
    for t in instant_instants(p):
        if abs(t - t0) < 1e-9 or int(round((t - t0) / PREDICTOR_STEP_S)) % 5 != 0:
            continue
        rows = p[p["time_s"] == t]
        ax.plot(rows["origin_s_m"] + rows["pred_s_m"], rows["pred_d_m"], color=HDV_COLOUR, lw=0.6, alpha=0.35,
                label="HDV predicted every 1 s" if first else None)
        first = False
    rows = p[np.isclose(p["time_s"], t0)].sort_values("step")
    ax.plot(rows["origin_s_m"] + rows["pred_s_m"], rows["pred_d_m"], color="navy", lw=1.0, ls=":", marker=".",
            ms=3, label=f"HDV predicted at t0 ({rows['predictor'].iloc[0]})")
    first = True
    for _, r in rows.dropna(subset=["semi_major_m"]).iterrows():
        if r["step"] % LABEL_EVERY != 0:
            continue
        es, ed = ellipse_points(r["origin_s_m"] + r["centre_s_m"], r["centre_d_m"], r["semi_major_m"],
                                r["semi_minor_m"], r["angle_rad"])
        ax.fill(es, ed, color=HDV_COLOUR, alpha=0.08, lw=0)
        ax.plot(es, ed, color=HDV_COLOUR, lw=0.8, alpha=0.8, label="95 % error ellipses (every 3rd point)"
                if first else None)
        first = False


def draw_labels(ax, ve, t0, s_low, s_high):
    """T_i (AV) and t_i (HDV) at t0 + i·3·0.2 s, with the vehicles' boxes at those instants."""
    for i in range(0, HORIZON_POINTS // LABEL_EVERY + 1):
        t = t0 + i * LABEL_EVERY * PREDICTOR_STEP_S
        for track, colour, name in ((ve.av, AV_COLOUR, "T"), (ve.hdv, HDV_COLOUR, "t")):
            p = position_at(track, t)
            if p is None or not s_low <= p[0] <= s_high:
                continue
            row = track.iloc[int(np.argmin(np.abs(track["time_s"].to_numpy() - t)))]
            bs, bd = box_points(p[0], p[1], heading_at(track, t), row["length_m"], row["width_m"])
            ax.plot(bs, bd, color=colour, lw=0.6, alpha=0.45)
            ax.plot(*p, "o", color=colour, ms=2.5)
            # Label on the side of the box away from the other vehicle.
            other = position_at(ve.hdv if name == "T" else ve.av, t)
            above = other is None or p[1] >= other[1]
            ax.annotate(f"{name}$_{{{i}}}$", p, textcoords="offset points", xytext=(0, 9 if above else -9),
                        ha="center", va="bottom" if above else "top", fontsize=7, color=colour,
                        bbox={"boxstyle": "round,pad=0.05", "fc": "white", "ec": "none", "alpha": 0.7})


def plot_min_distance(experiment, variants, safe_distance_m):
    """Empirical distribution functions of min_distance_m, one panel per speed class."""
    classes = experiment.speed_classes
    fig, axes = plt.subplots(1, len(classes), figsize=(5.0 * len(classes) + 0.5, 3.9), sharey=True, squeeze=False,
                             layout="constrained")
    m = experiment.metrics
    counts = []
    styles = ["-", "--", "-.", ":"]
    largest = max(1.0, float(np.nanmax(m["min_distance_m"].to_numpy(dtype=float))))
    for ax, speed_class in zip(axes[0], classes):
        for k, variant in enumerate(variants):
            rows = m[(m["speed_class"] == speed_class) & (m["variant"] == variant)]
            ok = np.sort(rows.loc[rows["status"] == "ok", "min_distance_m"].to_numpy(dtype=float))
            failed = int((rows["status"] != "ok").sum())
            counts.append((speed_class, variant, len(ok), failed))
            if ok.size == 0:
                continue
            below = int(np.sum(ok < safe_distance_m))
            y = np.arange(1, ok.size + 1) / ok.size
            ax.step(np.concatenate([[0.0], ok, [largest * 1.2]]), np.concatenate([[0.0], y, [1.0]]), where="post",
                    color=VARIANT_COLOURS[k % len(VARIANT_COLOURS)], lw=1.8 - 0.25 * k, ls=styles[k % len(styles)],
                    label=f"{variant}: n {ok.size}, {below} below S_saf")
        ax.axvline(safe_distance_m, color="k", ls="--", lw=1)
        ax.text(safe_distance_m, 1.0, f" S_saf = {safe_distance_m:g} m", fontsize=8, va="top", ha="left")
        ax.set_xscale("symlog", linthresh=1.0, linscale=0.6)
        ax.set_xlim(0.0, largest * 1.2)
        ticks = [t for t in (0, 0.5, 1, 2, 5, 10, 20, 50, 100) if t <= largest * 1.2]
        ax.set_xticks(ticks, [f"{t:g}" for t in ticks])
        ax.set_title(f"speed class: {speed_class}", fontsize=10)
        ax.set_xlabel("minimum AV–target box clearance [m]\n(linear axis below 1 m, logarithmic above)")
        ax.grid(alpha=0.3)
        ax.legend(loc="upper left", bbox_to_anchor=(0.0, 0.93), fontsize=7, framealpha=0.9)
    axes[0, 0].set_ylabel("fraction of episodes with clearance ≤ x")
    axes[0, 0].set_ylim(0.0, 1.03)
    return fig, counts


# ---- main -------------------------------------------------------------------------------------------------

def parse_list(text, what, convert=str):
    items = [x.strip() for x in text.split(",") if x.strip()]
    if not items:
        raise InputError(f"{what}: empty list")
    try:
        return [convert(x) for x in items]
    except ValueError:
        raise InputError(f"{what}: '{text}' is not a comma-separated list of {convert.__name__}") from None


def episode_figures(experiment, episode, variants, requested_instant, out_dir, index):
    speed_class = experiment.speed_class_of(episode)
    runs = [VariantEpisode(experiment, speed_class, v, episode) for v in variants]
    name = runs[0].name
    stem = f"{speed_class}_{name}"
    where = f"episode {episode} ({name}), speed class '{speed_class}'"
    columns = ", ".join(variants)
    title = f"{where} — {' vs '.join(variants)}"

    save(plot_speed(runs, title), out_dir, stem + "_speed",
         f"(a) Speed profile, {where}. One panel per variant ({columns}): the AV's speed |(v_x, v_y)| (solid red) "
         f"and the target HDV's speed (dashed blue) over the episode, from the episode CSV. The planned "
         f"reference speed is not logged, so it is not drawn.", index)

    instants = [key_instant(ve, requested_instant) for ve in runs]
    fig, stretches = plot_trajectories(runs, instants, title)
    rows = "; ".join(f"{ve.variant}: t0 = {t0:.1f} s, {why}" for ve, (t0, why) in zip(runs, instants))
    save(fig, out_dir, stem + "_trajectories",
         f"(b) Trajectories, {where}. One row per variant ({columns}) in the road frame: s along the road's "
         f"reference line, d to its left, lane boundaries dashed, the lateral axis stretched "
         f"×{min(stretches):.1f}–×{max(stretches):.1f} (ellipses and boxes are stretched with it). Solid: the "
         f"logged AV (red) and target HDV (blue) paths over the whole episode. Dotted navy with dots: the HDV's "
         f"prediction for the chosen plan made at the replanning instant t0 (25 points 0.2 s apart, from the "
         f"prediction log); blue ellipses: its 95 % error regions (centre with the calibration's bias, "
         f"semi-axes and angle to the road direction from the log) at every third point. T_i / t_i mark where "
         f"the AV / HDV actually were, with their boxes, at t0 + 3·i·0.2 s, so T_i and t_i (i ≥ 1) belong to "
         f"the i-th ellipse. Faint blue lines: the predictions made every 1 s at other instants. Closest "
         f"approach: the smallest box-to-box clearance between the AV and the target in the log, and (black ×, "
         f"when it differs) the smallest once either vehicle has moved {LATERAL_MOTION_M:g} m sideways. "
         f"Instants — "
         f"{rows}.", index)

    save(plot_heading_rate(runs, title), out_dir, stem + "_heading_rate",
         f"(c) Change rate of the heading angle, {where}. One panel per variant ({columns}): the difference of "
         f"consecutive heading_rad over the 0.1 s step, for the AV (solid red) and the target HDV (dashed "
         f"blue).", index)

    save(plot_phase_plane(runs, title), out_dir, stem + "_phase_plane",
         f"(d) Phase plane of the AV's lateral motion, {where}. One panel per variant ({columns}): yaw rate "
         f"(yaw_rate_radps, the plant state) against the side-slip angle β = atan2(v_y, v_x) of the body-frame "
         f"velocity, coloured by time; the black dot is the start. The panel titles give the largest |β| and "
         f"|r|.", index)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("experiment_dir")
    parser.add_argument("--episodes", help="comma-separated episode indices (default: per speed class, the "
                        "episode in which without_uncertainty comes closest to the target during the lane changes)")
    parser.add_argument("--variants", help="comma-separated variants side by side (default: with_uncertainty,"
                        "without_uncertainty when present, else all); also restricts the distribution figure")
    parser.add_argument("--instant", default="auto",
                        help="replanning instant [s] of the prediction drawn in the trajectory panels; auto "
                        f"(default): per variant, the last instant {AUTO_LEAD_S:g} s or more before the closest "
                        "approach; closest: the instant whose error ellipses the AV's future came closest to")
    parser.add_argument("--safe-distance", type=float, default=1.0,
                        help="S_saf [m] marked in the distribution figure (planner.safe_distance_m; the "
                        "experiment output does not record it; default 1.0)")
    parser.add_argument("--out", help="output directory (default: EXPERIMENT_DIR/figures)")
    parser.add_argument("--dpi", type=int, default=110, help="PNG resolution (default 110)")
    args = parser.parse_args(argv)
    DPI[0] = args.dpi
    try:
        experiment = Experiment(args.experiment_dir)
        if args.variants:
            variants = parse_list(args.variants, "--variants")
            unknown = [v for v in variants if v not in experiment.variants]
            if unknown:
                raise InputError(f"{experiment.metrics_path}: column 'variant': no rows for {unknown} (has "
                                 f"{experiment.variants})")
            pair = variants
            distribution_variants = variants
        else:
            pair = [v for v in ("with_uncertainty", "without_uncertainty") if v in experiment.variants]
            if len(pair) < 2:
                pair = experiment.variants
            distribution_variants = experiment.variants
        requested_instant = args.instant
        if args.instant not in ("auto", "closest"):
            try:
                requested_instant = float(args.instant)
            except ValueError:
                raise InputError(f"--instant: '{args.instant}' is not auto, closest or a time in seconds") from None
        if args.episodes:
            episodes = parse_list(args.episodes, "--episodes", int)
            how = "given by --episodes"
        else:
            episodes, reference = default_episodes(experiment)
            how = (f"chosen automatically: per speed class, the episode in which {reference} comes closest to "
                   f"the target once either vehicle has begun to change lanes")
            if not episodes:
                raise InputError(f"{experiment.metrics_path}: no 'ok' rows of variant {reference}")
        out_dir = args.out or os.path.join(args.experiment_dir, "figures")
        os.makedirs(out_dir, exist_ok=True)
        index = []
        for episode in episodes:
            episode_figures(experiment, episode, pair, requested_instant, out_dir, index)
        fig, counts = plot_min_distance(experiment, distribution_variants, args.safe_distance)
        failed = ", ".join(f"{c}/{v}: {f}" for c, v, _, f in counts if f)
        save(fig, out_dir, "min_distance",
             f"Empirical distribution function of the minimum AV–target box clearance per episode "
             f"(min_distance_m of metrics.csv), one panel per speed class, one line per variant "
             f"({', '.join(distribution_variants)}); the dashed line marks S_saf = {args.safe_distance:g} m and "
             f"the legend counts the episodes below it. Failed episodes are left out"
             f"{' (' + failed + ')' if failed else ' (there are none)'}.", index)
        write_index(out_dir, args.experiment_dir, episodes, how, index)
    except InputError as e:
        print(f"plot_experiment: error: {e}", file=sys.stderr)
        return 2
    return 0


def write_index(out_dir, experiment_dir, episodes, how, index):
    lines = [f"# Figures of {os.path.abspath(experiment_dir)}", "",
             f"Written by scripts/plot_experiment.py. Episodes {', '.join(map(str, episodes))} ({how}).", ""]
    for stem, caption in index:
        lines += [f"## {stem}", "", f"![{stem}]({stem}.png)", "", caption, ""]
    with open(os.path.join(out_dir, "index.md"), "w", encoding="utf-8") as f:
        f.write("\n".join(lines))


if __name__ == "__main__":
    sys.exit(main())
