#!/usr/bin/python3
"""The domain gap between SUMO teacher data and the NGSIM data (docs/results_real_data.md, "Domain gap").

Distributions of every vehicle's speed, space headway (front-to-front distance to the next vehicle ahead in
the same lane, as NGSIM's Space_Headway) and time headway (space headway / speed), and lateral speed (0.5 s
moving average of the lateral position, central difference), for SUMO run directories (`iaplan generate`
episode logs: every logged vehicle, background included) and for the NGSIM file (every row; its headway
column comes from the full data set, so leaders missing from the subset still count).

Prints a Markdown table of percentiles and writes a figure with the three distributions.

Usage: /usr/bin/python3 scripts/domain_gap.py FIGURE.png NGSIM.csv LABEL=RUN_DIR [LABEL=RUN_DIR ...]
       [--episodes N]   (SUMO: the first N episodes of each run; default 300)
"""
import argparse
import csv
import glob
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

FOOT = 0.3048
MAX_HEADWAY_M = 150.0


def smoothed_rate(values, dt):
    """Central difference of a 5-sample moving average (the import's lateral-speed estimate)."""
    if len(values) < 3:
        return np.zeros(len(values))
    kernel = np.ones(5) / 5.0
    padded = np.pad(values, 2, mode="edge")
    smooth = np.convolve(padded, kernel, mode="valid")
    rate = np.gradient(smooth, dt)
    return rate


def sumo_run(run_dir, episodes):
    speed, headway, time_headway, lateral = [], [], [], []
    files = sorted(glob.glob(os.path.join(run_dir, "episodes", "*.csv")))[:episodes]
    for path in files:
        with open(path) as f:
            rows = list(csv.DictReader(f))
        t = np.array([float(r["time_s"]) for r in rows])
        ids = np.array([r["vehicle_id"] for r in rows])
        x = np.array([float(r["x_m"]) for r in rows])
        y = np.array([float(r["y_m"]) for r in rows])
        v = np.array([float(r["vx_mps"]) for r in rows])
        lane = np.array([int(r["lane_index"]) for r in rows])
        speed.append(v)
        for vid in set(ids):
            m = ids == vid
            lateral.append(smoothed_rate(y[m][np.argsort(t[m])], 0.1))
        # Headway per step and lane: sorted by x, the next vehicle ahead (the roads are straight along +x).
        key = np.round(t * 10).astype(int) * 100 + lane
        order = np.lexsort((x, key))
        k, xs, vs = key[order], x[order], v[order]
        same = k[1:] == k[:-1]
        gap = (xs[1:] - xs[:-1])[same]
        follower_speed = vs[:-1][same]
        keep = gap < MAX_HEADWAY_M
        headway.append(gap[keep])
        time_headway.append(gap[keep] / np.maximum(follower_speed[keep], 0.1))
    return {"speed": np.concatenate(speed), "headway": np.concatenate(headway),
            "time_headway": np.concatenate(time_headway), "lateral": np.abs(np.concatenate(lateral)),
            "episodes": len(files)}


def ngsim(path):
    d = np.genfromtxt(path, delimiter=",", names=True)
    vid, t = d["Vehicle_ID"].astype(int), d["Global_Time"]
    speed = d["v_Vel"] * FOOT
    headway = d["Space_Headway"] * FOOT
    keep = (headway > 0) & (headway < MAX_HEADWAY_M)
    lateral = []
    for v in np.unique(vid):
        m = vid == v
        order = np.argsort(t[m])
        lateral.append(smoothed_rate(d["Local_X"][m][order] * FOOT, 0.1))
    return {"speed": speed, "headway": headway[keep],
            "time_headway": headway[keep] / np.maximum(speed[keep], 0.1), "lateral": np.abs(np.concatenate(lateral)),
            "episodes": len(np.unique(vid))}


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("figure")
    p.add_argument("ngsim")
    p.add_argument("runs", nargs="+", help="LABEL=RUN_DIR")
    p.add_argument("--episodes", type=int, default=300)
    a = p.parse_args()
    sets = {}
    for spec in a.runs:
        label, run_dir = spec.split("=", 1)
        sets[label] = sumo_run(run_dir, a.episodes)
    sets["NGSIM US-101 (real)"] = ngsim(a.ngsim)

    quantities = [("speed", "speed [m/s]", (0, 35)), ("headway", "space headway [m]", (0, MAX_HEADWAY_M)),
                  ("time_headway", "time headway [s]", (0, 8)), ("lateral", "|lateral speed| [m/s]", (0, 2.0))]
    print("| data | quantity | 5 % | 25 % | 50 % | 75 % | 95 % | share |")
    print("|---|---|---:|---:|---:|---:|---:|---:|")
    for label, s in sets.items():
        for key, name, _ in quantities:
            q = np.percentile(s[key], [5, 25, 50, 75, 95])
            extra = ""
            if key == "lateral":
                extra = f"{100.0 * np.mean(s[key] > 0.5):.1f} % of steps > 0.5 m/s"
            print(f"| {label} | {name} | " + " | ".join(f"{v:.2f}" for v in q) + f" | {extra} |")
    fig, axes = plt.subplots(1, len(quantities), figsize=(4.0 * len(quantities), 3.6))
    for ax, (key, name, (lo, hi)) in zip(axes, quantities):
        # Speeds: bins of 2 ft/s, so NGSIM's quantised v_Vel does not alias into a comb.
        bins = np.arange(lo, hi + 1e-9, 2 * FOOT) if key == "speed" else np.linspace(lo, hi, 50)
        for label, s in sets.items():
            ax.hist(np.clip(s[key], lo, hi), bins=bins, density=True, histtype="step", lw=1.5, label=label)
        ax.set_xlabel(name)
        ax.set_ylabel("density")
        if key == "lateral":
            ax.set_yscale("log")
    axes[1].legend(fontsize=7, loc="upper right")
    fig.suptitle("Domain gap: SUMO teacher data vs NGSIM US-101 (every vehicle; headways < "
                 f"{MAX_HEADWAY_M:.0f} m; values beyond the axis are piled at its end)", fontsize=9)
    fig.tight_layout()
    fig.savefig(a.figure, dpi=130)
    print(f"wrote {a.figure}")


if __name__ == "__main__":
    main()
