#!/usr/bin/python3
"""Per-step coverage of calibrated error regions, from the JSON reports of `iaplan coverage`.

Usage:
  /usr/bin/python3 scripts/plot_coverage.py REPORT.json [REPORT2.json ...] [--labels A,B,...] --out FILE.png
                                            [--target 0.95] [--band 0.93,0.97] [--dpi N]

`iaplan coverage --out FILE` writes FILE (Markdown) and FILE.json: {predictor name: {inside_fraction: [25],
whole_trajectory, area_m2: [25], mean_area_m2, samples}}. One line per (report, predictor name): the
fraction of samples whose true position lies inside the region at each horizon step, with a Wilson 95 %
interval (n = samples per step), against the target and its tolerance band; a second panel gives the
region's area per step. A caption file FILE.txt is written next to the PNG. Malformed reports name the file
and key and exit with status 2.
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
from iaplan_logs import InputError, read_json  # noqa: E402

PREDICTOR_STEP_S = 0.2  # [s] spacing of the horizon steps
HORIZON_POINTS = 25
STYLES = [("-", "o"), ("--", "s"), ("-.", "^"), (":", "D")]  # equal curves stay visible on top of each other
COLOURS = ["tab:blue", "tab:red", "tab:green", "tab:orange", "tab:purple", "tab:brown", "tab:olive", "tab:cyan"]


def wilson(p, n, z=1.959963984540054):
    """Wilson score interval of a proportion p observed in n trials."""
    if n <= 0:
        return math.nan, math.nan
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return centre - half, centre + half


def read_report(path):
    """[(name, {inside_fraction, area_m2, whole_trajectory, mean_area_m2, samples})] of one report."""
    report = read_json(path)
    if not isinstance(report, dict) or not report:
        raise InputError(f"{path}: expected an object {{predictor name: coverage}} as written by `iaplan coverage`")
    out = []
    for name, entry in report.items():
        if not isinstance(entry, dict):
            raise InputError(f"{path}: key '{name}' is not an object")
        for key in ("inside_fraction", "area_m2"):
            values = entry.get(key)
            if not isinstance(values, list) or len(values) != HORIZON_POINTS or \
                    not all(isinstance(v, (int, float)) and math.isfinite(v) for v in values):
                raise InputError(f"{path}: key '{name}.{key}' must be a list of {HORIZON_POINTS} finite numbers")
        for key in ("samples", "whole_trajectory", "mean_area_m2"):
            if not isinstance(entry.get(key), (int, float)):
                raise InputError(f"{path}: key '{name}.{key}' missing or not a number")
        out.append((name, entry))
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("reports", nargs="+", help="FILE.json written by `iaplan coverage --out FILE`")
    parser.add_argument("--labels", help="comma-separated label per report (default: the file names)")
    parser.add_argument("--out", required=True, help="PNG to write (a caption FILE.txt is written next to it)")
    parser.add_argument("--target", type=float, default=0.95, help="coverage the regions aim at (default 0.95)")
    parser.add_argument("--band", default="0.93,0.97", help="tolerance band low,high (default 0.93,0.97)")
    parser.add_argument("--dpi", type=int, default=110, help="PNG resolution (default 110)")
    args = parser.parse_args(argv)
    try:
        labels = [x.strip() for x in args.labels.split(",")] if args.labels else \
            [os.path.basename(r).removesuffix(".json").removesuffix(".md") for r in args.reports]
        if len(labels) != len(args.reports):
            raise InputError(f"--labels: {len(labels)} label(s) for {len(args.reports)} report(s)")
        try:
            band = [float(x) for x in args.band.split(",")]
        except ValueError:
            band = []
        if len(band) != 2 or not 0.0 <= band[0] < band[1] <= 1.0:
            raise InputError(f"--band: '{args.band}' is not 'low,high' with 0 <= low < high <= 1")
        series = []
        for path, label in zip(args.reports, labels):
            entries = read_report(path)
            for name, entry in entries:
                series.append((label if len(entries) == 1 else f"{label}: {name}", name, path, entry))
        draw(series, args.target, band, args.out, args.dpi)
    except InputError as e:
        print(f"plot_coverage: error: {e}", file=sys.stderr)
        return 2
    return 0


def draw(series, target, band, out, dpi):
    steps = np.arange(1, HORIZON_POINTS + 1)
    horizon = steps * PREDICTOR_STEP_S
    fig, (ax, ax_area) = plt.subplots(1, 2, figsize=(11.0, 5.0), layout="constrained",
                                      gridspec_kw={"width_ratios": [1.6, 1.0]})
    ax.axhspan(band[0], band[1], color="0.85", label=f"band {band[0]:g}–{band[1]:g}")
    ax.axhline(target, color="k", lw=1, ls="--", label=f"target {target:g}")
    low_y = band[0]
    lines = []
    for k, (label, name, path, entry) in enumerate(series):
        colour = COLOURS[k % len(COLOURS)]
        style, marker = STYLES[k % len(STYLES)]
        inside = np.array(entry["inside_fraction"], dtype=float)
        n = int(entry["samples"])
        interval = np.array([wilson(p, n) for p in inside])
        ax.fill_between(horizon, interval[:, 0], interval[:, 1], color=colour, alpha=0.15, lw=0)
        ax.plot(horizon, inside, color=colour, ls=style, marker=marker, ms=3, lw=1.4,
                label=f"{label} (n {n}, whole trajectory {entry['whole_trajectory']:.3f})")
        ax_area.plot(horizon, entry["area_m2"], color=colour, ls=style, marker=marker, ms=5 - k % 3, lw=1.4,
                     mfc="none", label=label)
        low_y = min(low_y, float(np.nanmin(interval[:, 0])), float(inside.min()))
        outside = int(np.sum((inside < band[0]) | (inside > band[1])))
        lines.append(f"{label} ({path}; predictor '{name}'): {n} samples, inside fraction "
                     f"{inside.min():.3f}–{inside.max():.3f} over the steps, {outside} of {HORIZON_POINTS} steps "
                     f"outside the band, whole trajectory {entry['whole_trajectory']:.3f}, mean area "
                     f"{entry['mean_area_m2']:.2f} m²")
    ax.set_ylim(max(0.0, low_y - 0.02), 1.005)
    ax.set_xlim(0.0, horizon[-1] + 0.1)
    ax.set_xlabel("prediction horizon [s] (step × 0.2 s)")
    ax.set_ylabel("fraction of true positions inside the region")
    ax.set_title("Per-step coverage (shaded: Wilson 95 % interval)", fontsize=10)
    ax.grid(alpha=0.3)
    # Below the axes: inside, it hid the first steps of a curve far under the band.
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2, fontsize=7, framealpha=0.9)
    ax_area.set_yscale("log")
    ax_area.set_xlabel("prediction horizon [s]")
    ax_area.set_ylabel("region area [m²] (log)")
    ax_area.set_title("Area of the error region", fontsize=10)
    ax_area.grid(alpha=0.3, which="both")
    ax_area.legend(loc="lower right", fontsize=7)
    out_dir = os.path.dirname(os.path.abspath(out))
    os.makedirs(out_dir, exist_ok=True)
    fig.savefig(out, dpi=dpi, metadata={"Software": None})
    plt.close(fig)
    caption = (f"Per-step coverage of the calibrated error regions (left) and their area (right) over the 25 "
               f"horizon steps, from `iaplan coverage` reports. Dashed: target {target:g}; grey: the band "
               f"{band[0]:g}–{band[1]:g}. The shaded Wilson intervals treat the samples as independent, which "
               f"overstates the precision for closed-loop logs (consecutive replanning instants overlap). "
               + "; ".join(lines) + ".")
    with open(os.path.splitext(out)[0] + ".txt", "w", encoding="utf-8") as f:
        f.write(caption + "\n")
    print(f"plot_coverage: wrote {out}", file=sys.stderr)


if __name__ == "__main__":
    sys.exit(main())
