#!/usr/bin/env python3
"""Figures of a forced-merge experiment (`iaplan experiment --config configs/merge.yaml`; issue 18, item 7).

    plot_merge.py EXPERIMENT_DIR --out DIR [--reference with_uncertainty] [--contrast cv_predictor]

Writes into DIR:
  merge_success_vs_density.png  merge success per variant against the density of the target lane at the
                                start (HDVs per km within 150 m of the AV, t = 0.1 s; the encounter is paired,
                                so every variant sees the same density), Wilson 95 % intervals per bin;
  merge_episode.png             one encounter where --reference merges and --contrast does not (frozen, or
                                no merge before the lane's end): both AVs' paths and the HDVs of the
                                reference run, in road coordinates;
  merge_figures.md              captions and the episode chosen.
Runs under /usr/bin/python3 (Debian's matplotlib, numpy, pandas). Exits 2 naming the file or column when the
experiment is not a merge experiment.
"""
import argparse
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

LANE_WIDTH_M = 3.5


class InputError(Exception):
    pass


def wilson(k, n, z=1.96):
    if n == 0:
        return float("nan"), float("nan")
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return c - h, c + h


def read_metrics(exp):
    path = os.path.join(exp, "metrics.csv")
    if not os.path.exists(path):
        raise InputError(f"{path}: missing (expected the output folder of iaplan experiment)")
    rows = list(csv.DictReader(open(path, newline="", encoding="utf-8")))
    if not rows or "merge_success" not in rows[0]:
        raise InputError(f"{path}: no column merge_success (run the experiment with configs/merge.yaml)")
    return rows


def episode_csv(exp, speed_class, variant, episode):
    return os.path.join(exp, "runs", speed_class, variant, "episodes", f"ep{int(episode):06d}.csv")


def start_density(path, window_m=150.0):
    """HDVs per km in the AV's target lane (the lane left of the AV) within window_m of it at the first row."""
    first_t, av, hdvs = None, None, []
    with open(path, newline="", encoding="utf-8") as f:
        for r in csv.DictReader(f):
            if first_t is None:
                first_t = r["time_s"]
            if r["time_s"] != first_t:
                break
            if r["role"] == "AV":
                av = r
            else:
                hdvs.append(r)
    if av is None:
        raise InputError(f"{path}: no AV row at the first time step")
    target_y = float(av["y_m"]) + LANE_WIDTH_M
    near = [h for h in hdvs
            if abs(float(h["y_m"]) - target_y) < 0.5 * LANE_WIDTH_M and abs(float(h["x_m"]) - float(av["x_m"])) <= window_m]
    return 1000.0 * len(near) / (2 * window_m)


def density_figure(rows, exp, out_png, variants):
    ok = [r for r in rows if r["status"] == "ok"]
    reference = variants[0]
    density = {}
    for r in ok:
        if r["variant"] == reference:
            density[(r["speed_class"], r["episode"])] = start_density(
                episode_csv(exp, r["speed_class"], reference, r["episode"]))
    values = sorted(density.values())
    if not values:
        raise InputError(f"{exp}: no successful {reference} run")
    edges = [values[int(q * (len(values) - 1))] for q in (0.0, 0.25, 0.5, 0.75, 1.0)]
    edges[-1] += 1e-9
    centres = [0.5 * (a + b) for a, b in zip(edges[:-1], edges[1:])]
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    lowest = 1.0
    for i, v in enumerate(variants):
        xs, ys, lo, hi = [], [], [], []
        for b in range(len(edges) - 1):
            sel = [r for r in ok if r["variant"] == v and (r["speed_class"], r["episode"]) in density
                   and edges[b] <= density[(r["speed_class"], r["episode"])] < edges[b + 1]]
            if not sel:
                continue
            k = sum(float(r["merge_success"]) > 0.5 for r in sel)
            lw, up = wilson(k, len(sel))
            xs.append(centres[b] + (i - len(variants) / 2) * 0.6)
            ys.append(k / len(sel))
            lo.append(max(0.0, k / len(sel) - lw))  # rounding: Wilson's bounds at k = 0 or n are the rate itself
            hi.append(max(0.0, up - k / len(sel)))
            lowest = min(lowest, lw)
        ax.errorbar(xs, ys, yerr=[lo, hi], marker="o", capsize=3, label=v)
    ax.set_xlabel("target-lane density at the start [HDVs/km within 150 m of the AV] (quartile bins)")
    ax.set_ylabel("merge success")
    ax.set_ylim(max(0.0, math.floor(lowest * 20.0) / 20.0 - 0.05), 1.02)  # the intervals, not the empty scale below
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower left")
    fig.tight_layout()
    fig.savefig(out_png, dpi=120)
    plt.close(fig)
    return edges


def read_tracks(path):
    tracks = {}
    with open(path, newline="", encoding="utf-8") as f:
        for r in csv.DictReader(f):
            tracks.setdefault((r["vehicle_id"], r["role"]), []).append((float(r["time_s"]), float(r["x_m"]), float(r["y_m"])))
    return tracks


def episode_figure(rows, exp, out_png, reference, contrast):
    by = {(r["variant"], r["speed_class"], r["episode"]): r for r in rows if r["status"] == "ok"}
    chosen = None
    # Best: the reference merges without stopping where the contrast does not merge; else any merge of the
    # reference where the contrast fails.
    for need_moving in (True, False):
        for (v, cls, ep), r in sorted(by.items(), key=lambda kv: (kv[0][1], int(kv[0][2]))):
            if v != reference or float(r["merge_success"]) < 0.5 or (need_moving and float(r["frozen"]) > 0.5):
                continue
            other = by.get((contrast, cls, ep))
            if other is not None and float(other["merge_success"]) < 0.5:
                chosen = (cls, ep, r, other)
                break
        if chosen:
            break
    if chosen is None:
        for (v, cls, ep), r in sorted(by.items(), key=lambda kv: (kv[0][1], int(kv[0][2]))):
            other = by.get((contrast, cls, ep))
            if v == reference and float(r["merge_success"]) > 0.5 and other is not None and \
                    float(other["lane_change_time_s"] or "nan") > float(r["lane_change_time_s"] or "nan"):
                chosen = (cls, ep, r, other)
                break
    if chosen is None:
        return None
    cls, ep, r, other = chosen
    ref_tracks = read_tracks(episode_csv(exp, cls, reference, ep))
    con_tracks = read_tracks(episode_csv(exp, cls, contrast, ep))
    fig, ax = plt.subplots(figsize=(9, 3.6))
    for (vid, role), pts in ref_tracks.items():
        if role == "AV":
            continue
        ax.plot([p[1] for p in pts], [p[2] for p in pts], color="0.7", lw=1)
        ax.plot(pts[-1][1], pts[-1][2], "s", color="0.6", ms=3)
    for tracks, variant, colour in ((ref_tracks, reference, "tab:blue"), (con_tracks, contrast, "tab:red")):
        av = next(p for (vid, role), p in tracks.items() if role == "AV")
        ax.plot([p[1] for p in av], [p[2] for p in av], color=colour, lw=2, label=f"AV, {variant}")
        for p in av[::20]:
            ax.annotate(f"{p[0]:.0f}", (p[1], p[2]), fontsize=6, color=colour)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"{cls} class, episode {ep}: {reference} merges (t = {float(r['lane_change_time_s'] or 'nan'):.1f} s), "
                 f"{contrast} {'is frozen' if float(other['frozen']) > 0.5 else 'does not merge'}", fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out_png, dpi=120)
    plt.close(fig)
    return cls, ep


def main(argv):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("experiment")
    p.add_argument("--out", required=True)
    p.add_argument("--reference", default="with_uncertainty")
    p.add_argument("--contrast", default="cv_predictor")
    a = p.parse_args(argv)
    try:
        rows = read_metrics(a.experiment)
        variants = list(dict.fromkeys(r["variant"] for r in rows))
        for v in (a.reference, a.contrast):
            if v not in variants:
                raise InputError(f"{a.experiment}/metrics.csv: no variant '{v}' (has: {', '.join(variants)})")
        os.makedirs(a.out, exist_ok=True)
        ordered = [a.reference] + [v for v in variants if v != a.reference]
        edges = density_figure(rows, a.experiment, os.path.join(a.out, "merge_success_vs_density.png"), ordered)
        chosen = episode_figure(rows, a.experiment, os.path.join(a.out, "merge_episode.png"), a.reference, a.contrast)
    except InputError as e:
        print(f"plot_merge.py: {e}", file=sys.stderr)
        return 2
    md = ["# Forced-merge figures\n",
          f"![merge success vs density](merge_success_vs_density.png)\n\nMerge success per variant against the "
          f"target lane's density at the start (quartile bins, edges {', '.join(f'{e:.1f}' for e in edges)} "
          f"HDVs/km), Wilson 95 % intervals.\n"]
    if chosen:
        md.append(f"![episode](merge_episode.png)\n\nSpeed class {chosen[0]}, episode {chosen[1]}: the AV under "
                  f"{a.reference} (blue) and {a.contrast} (red), times in s along the paths; grey: the HDVs of the "
                  f"{a.reference} run.\n")
    else:
        md.append(f"No encounter where {a.reference} merges and {a.contrast} does not (or merges later): no episode "
                  "figure.\n")
    tmp = os.path.join(a.out, "merge_figures.md.tmp")
    open(tmp, "w").write("\n".join(md))
    os.replace(tmp, os.path.join(a.out, "merge_figures.md"))
    print(os.path.join(a.out, "merge_figures.md"))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
