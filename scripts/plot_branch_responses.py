#!/usr/bin/python3
"""How much the target's response depends on the AV's plan in counterfactual runs (`iaplan counterfactual`).

For each run directory, per scene, the largest true difference between the target's 5 s response to a candidate
and its response to the driven plan (branches.csv, column true_difference_to_driven_m, over the scene's scored
branches). A plan-sensitivity slope is only informative on scenes where that difference is large: where no
candidate changes the response, every pair's true difference is near 0 and the slope fits noise. Writes a
cumulative distribution per run (PNG), a caption file next to it, and prints a table (Markdown).

Usage:
  /usr/bin/python3 scripts/plot_branch_responses.py RUN_DIR [RUN_DIR ...] [--labels A,B,...] --out FILE.png
                                                   [--threshold-m 1.0] [--dpi N]
Malformed input names the file and column and exits with status 2.
"""

import argparse
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from iaplan_logs import InputError, read_csv  # noqa: E402

REQUIRED = ["scene", "plan", "model", "status", "true_difference_to_driven_m"]


def scene_maxima(run_dir):
    """Per scene, the largest true difference of a scored candidate's response to the driven one's [m]."""
    path = os.path.join(run_dir, "branches.csv")
    table = read_csv(path, REQUIRED, ["scene", "plan"], "an `iaplan counterfactual` branches table")
    # The true response does not depend on the model: take each (scene, plan) once, from its scored rows.
    ok = table[table["status"] == "ok"].drop_duplicates(["scene", "plan"])
    if ok.empty:
        raise InputError(f"{path}: no branch with status 'ok'")
    values = ok["true_difference_to_driven_m"].astype(float)
    if not np.isfinite(values.to_numpy()).all():
        raise InputError(f"{path}: column 'true_difference_to_driven_m': a scored branch has no finite value")
    ok = ok.assign(true_difference_to_driven_m=values)
    return ok.groupby("scene")["true_difference_to_driven_m"].max().to_numpy(), len(ok)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("runs", nargs="+", metavar="RUN_DIR")
    parser.add_argument("--labels", help="comma-separated, one per RUN_DIR (default: the directory names)")
    parser.add_argument("--out", required=True, help="PNG file")
    parser.add_argument("--threshold-m", type=float, default=1.0,
                        help="a scene 'responds' if some candidate changes the response by more than this [m]")
    parser.add_argument("--dpi", type=int, default=110)
    args = parser.parse_args()
    labels = args.labels.split(",") if args.labels else [os.path.basename(os.path.normpath(r)) for r in args.runs]
    if len(labels) != len(args.runs):
        raise InputError(f"--labels: {len(labels)} labels for {len(args.runs)} run directories")
    if not args.threshold_m > 0:
        raise InputError(f"--threshold-m: {args.threshold_m} is not a positive distance in metres")

    fig, ax = plt.subplots(figsize=(7.0, 4.2))
    rows = ["| run | scenes | branches | median of the largest difference [m] | scenes above "
            f"{args.threshold_m:g} m |", "|---|---:|---:|---:|---:|"]
    for run, label in zip(args.runs, labels):
        maxima, branches = scene_maxima(run)
        x = np.sort(maxima)
        y = np.arange(1, len(x) + 1) / len(x)
        above = float(np.mean(maxima > args.threshold_m))
        ax.step(np.maximum(x, 1e-3), y, where="post", label=f"{label} ({above:.0%} of scenes > {args.threshold_m:g} m)")
        rows.append(f"| {label} | {len(maxima)} | {branches} | {np.median(maxima):.2f} | {above:.0%} |")
    ax.axvline(args.threshold_m, color="0.5", linestyle=":", linewidth=1)
    ax.set_xscale("log")
    ax.set_xlim(1e-3, None)
    ax.set_xlabel("largest change of the target's 5 s response over the scene's candidates [m] (log)")
    ax.set_ylabel("share of scenes")
    ax.set_title("How much SUMO's target answers the AV's plan")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    fig.savefig(args.out, dpi=args.dpi)
    caption = (f"Cumulative share of scenes by the largest distance [m] between the target's true 5 s response to "
               f"a candidate plan and its response to the driven plan (SUMO re-simulation, branches.csv). Values "
               f"below 1 mm are drawn at 1 mm. Runs: {', '.join(f'{l} = {r}' for l, r in zip(labels, args.runs))}.")
    with open(os.path.splitext(args.out)[0] + ".txt", "w", encoding="utf-8") as f:
        f.write(caption + "\n")
    print("\n".join(rows))


if __name__ == "__main__":
    try:
        main()
    except InputError as e:
        print(f"error: {e}", file=sys.stderr)
        sys.exit(2)
