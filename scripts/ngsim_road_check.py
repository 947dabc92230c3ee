#!/usr/bin/python3
"""How straight is the NGSIM road? (docs/ngsim_import.md, "The straight-road assumption")

`iaplan import-ngsim` takes the road as straight along Local_Y, with one lateral centre per lane (the median
Local_X of the lane's rows). This script measures how well that holds:
  1. lane-centre residuals: per lane and 20 m bin of Local_Y, the median Local_X minus the lane's overall
     median (a curved or drifting lane shows as a trend along Local_Y);
  2. lateral drift of lane-keeping vehicles: for every stretch of a track that keeps one Lane_ID for at
     least 10 s and 60 m, the least-squares slope of Local_X over Local_Y [m per 100 m] and the RMS residual
     about that line.
Prints the numbers and writes a figure (lane-centre residuals along the road, drift slopes).

Usage: /usr/bin/python3 scripts/ngsim_road_check.py NGSIM.csv FIGURE.png
"""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

FOOT = 0.3048


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    data = np.genfromtxt(sys.argv[1], delimiter=",", names=True)
    vid = data["Vehicle_ID"].astype(int)
    x = data["Local_X"] * FOOT
    y = data["Local_Y"] * FOOT
    lane = data["Lane_ID"].astype(int)
    t = data["Global_Time"]

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.2))
    print("1. lane-centre residuals (median Local_X per 20 m of Local_Y minus the lane's median) [m]:")
    bins = np.arange(0.0, y.max() + 20.0, 20.0)
    for l in sorted(set(lane)):
        m = lane == l
        centre = np.median(x[m])
        mids, res = [], []
        for a, b in zip(bins[:-1], bins[1:]):
            k = m & (y >= a) & (y < b)
            if k.sum() >= 30:
                mids.append(0.5 * (a + b))
                res.append(np.median(x[k]) - centre)
        res = np.array(res)
        if len(res) == 0:
            continue
        print(f"   lane {l}: {m.sum():6d} rows, centre {centre:5.2f} m, residual max |.| {np.abs(res).max():.2f} m, "
              f"RMS {np.sqrt(np.mean(res ** 2)):.2f} m over {len(res)} bins")
        ax1.plot(mids, res, ".-", label=f"lane {l}")
    ax1.axhline(0.0, color="k", lw=0.5)
    ax1.set_xlabel("Local_Y [m]")
    ax1.set_ylabel("lane-centre residual [m]")
    ax1.set_title("median Local_X per 20 m minus the lane's median", fontsize=9)
    ax1.legend(fontsize=7)

    slopes, rms = [], []
    for v in sorted(set(vid)):
        m = vid == v
        order = np.argsort(t[m])
        lanes, xs, ys = lane[m][order], x[m][order], y[m][order]
        # Runs of one Lane_ID (lane-keeping stretches), at least 10 s and 60 m long.
        cuts = np.flatnonzero(np.diff(lanes) != 0) + 1
        for a, b in zip(np.r_[0, cuts], np.r_[cuts, len(lanes)]):
            if b - a < 100 or ys[b - 1] - ys[a] < 60.0:
                continue
            k, c = np.polyfit(ys[a:b], xs[a:b], 1)
            slopes.append(100.0 * k)
            rms.append(np.sqrt(np.mean((xs[a:b] - (c + k * ys[a:b])) ** 2)))
    slopes, rms = np.array(slopes), np.array(rms)
    print(f"2. {len(slopes)} lane-keeping stretches (one Lane_ID, >= 10 s, >= 60 m):")
    print(f"   drift slope [m per 100 m]: median {np.median(slopes):+.3f}, 5th-95th percentile "
          f"{np.percentile(slopes, 5):+.3f} ... {np.percentile(slopes, 95):+.3f}, mean |slope| {np.abs(slopes).mean():.3f}")
    print(f"   RMS residual about the fitted line [m]: median {np.median(rms):.3f}, 95th percentile "
          f"{np.percentile(rms, 95):.3f}")
    ax2.hist(slopes, bins=30, color="tab:blue")
    ax2.set_xlabel("lateral drift of lane-keeping stretches [m per 100 m of Local_Y]")
    ax2.set_ylabel("stretches (one Lane_ID, >= 10 s, >= 60 m)")
    ax2.set_title(f"{len(slopes)} stretches; median RMS about their line {np.median(rms):.2f} m", fontsize=9)
    fig.suptitle("NGSIM US-101 subset: the straight-road assumption", fontsize=10)
    fig.tight_layout()
    fig.savefig(sys.argv[2], dpi=130)
    print(f"wrote {sys.argv[2]}")


if __name__ == "__main__":
    main()
