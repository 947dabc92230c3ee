#!/usr/bin/python3
"""Merges compare-predictors tables of the sim-to-real chain into one table and figure.

Rows: every network of every table (by its label; a teacher given to several tables appears once per
label), with ADE, FDE and RMSE at 1-5 s as mean ± std (min-max) over seeds, and the ratios to constant
velocity beside the NGSIM literature's (RMSE at 5 s: CS-LSTM 4.37 m = 0.65x CV, PiP 4.04 m = 0.60x CV of
6.68 m). Checks the two targets of docs/results_real_data.md: the best real-data model's FDE <= 0.70x CV, and
transfer from SUMO (real_student, real_finetune) better than real_scratch.

Usage: /usr/bin/python3 scripts/sim_to_real_table.py OUT_PREFIX COMPARE_DIR [COMPARE_DIR ...]
Writes OUT_PREFIX.md, OUT_PREFIX.json and OUT_PREFIX.png.
"""
import json
import os
import sys

import matplotlib
import matplotlib.ticker

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

COLUMNS = ["ade_m", "fde_m"] + [f"rmse_{s}s_m" for s in range(1, 6)]
TITLES = ["ADE", "FDE"] + [f"RMSE {s} s" for s in range(1, 6)]
LITERATURE = [("CS-LSTM (full NGSIM)", 4.37 / 6.68), ("PiP (full NGSIM)", 4.04 / 6.68)]


def stats(values):
    n = len(values)
    mean = sum(values) / n
    std = (sum((v - mean) ** 2 for v in values) / (n - 1)) ** 0.5 if n > 1 else 0.0
    return {"n": n, "mean": mean, "std": std, "min": min(values), "max": max(values)}


def cell(s):
    if s["n"] == 1:
        return f"{s['mean']:.2f}"
    return f"{s['mean']:.2f} ± {s['std']:.2f} ({s['min']:.2f}–{s['max']:.2f})"


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    prefix, dirs = sys.argv[1], sys.argv[2:]
    rows = {}  # label → {"models": [...], "table": dir}
    test = None
    for d in dirs:
        with open(os.path.join(d, "table.json")) as f:
            t = json.load(f)
        if test is None:
            test = t["test"]
        elif t["test"] != test:
            sys.exit(f"{d}: scored on another test set than {dirs[0]}")
        for m in t["models"]:
            label = m["label"]
            if label in rows and rows[label]["table"] != d:
                continue  # cv/ca appear in every table; keep the first
            rows.setdefault(label, {"network": m["network"], "table": d, "models": []})["models"].append(m)
    summary = {}
    for label, r in rows.items():
        summary[label] = {c: stats([m["scores"][c] for m in r["models"]]) for c in COLUMNS}
        summary[label]["network"] = r["network"]
        summary[label]["table"] = r["table"]
    cv = summary["cv"]
    lines = [f"Test set: {test['samples']} windows ({test['source']}). Mean ± std (min–max) over seeds; one value "
             "where there is one model.", "",
             "| model | models | " + " | ".join(f"{t} [m]" for t in TITLES) + " | FDE / CV | RMSE 5 s / CV |",
             "|---|---:|" + "---:|" * (len(TITLES) + 2)]
    for label, s in summary.items():
        ratio_fde = s["fde_m"]["mean"] / cv["fde_m"]["mean"]
        ratio_rmse = s["rmse_5s_m"]["mean"] / cv["rmse_5s_m"]["mean"]
        lines.append(f"| {label} | {s['ade_m']['n']} | " + " | ".join(cell(s[c]) for c in COLUMNS) +
                     f" | {ratio_fde:.2f} | {ratio_rmse:.2f} |")
    for name, ratio in LITERATURE:
        lines.append(f"| {name} | – | " + " | ".join("–" for _ in COLUMNS[:-1]) +
                     f" | {ratio * 6.68:.2f} (lit.) | – | {ratio:.2f} |")
    real = {k: v for k, v in summary.items() if v["network"] not in ("teacher", "cv", "ca")}
    best = min(real, key=lambda k: real[k]["fde_m"]["mean"]) if real else None
    lines.append("")
    if best:
        r = real[best]["fde_m"]["mean"] / cv["fde_m"]["mean"]
        lines.append(f"- Best real-data model by FDE: **{best}**, {real[best]['fde_m']['mean']:.2f} m = {r:.2f}× "
                     f"constant velocity (target ≤ 0.70×: {'met' if r <= 0.70 else 'not met'}).")
    if "real_scratch" in summary:
        scratch = summary["real_scratch"]["fde_m"]["mean"]
        for label in [k for k in summary if k.startswith("real_") and k != "real_scratch"]:
            f = summary[label]["fde_m"]["mean"]
            lines.append(f"- {label} vs real_scratch: FDE {f:.2f} vs {scratch:.2f} m ({100 * (f - scratch) / scratch:+.1f} %), "
                         f"ADE {summary[label]['ade_m']['mean']:.2f} vs {summary['real_scratch']['ade_m']['mean']:.2f} m.")
    with open(prefix + ".md", "w") as f:
        f.write("\n".join(lines) + "\n")
    with open(prefix + ".json", "w") as f:
        json.dump({"test": test, "summary": summary}, f, indent=1)
    print("\n".join(lines))

    labels = [k for k in summary if k != "ca"]
    fig, axes = plt.subplots(1, 2, figsize=(max(8, 1.1 * len(labels) + 3), 4.4))
    for ax, c, name in zip(axes, ["ade_m", "fde_m"], ["ADE [m]", "FDE [m]"]):
        means = [summary[k][c]["mean"] for k in labels]
        stds = [summary[k][c]["std"] for k in labels]
        colours = ["tab:gray" if summary[k]["network"] == "cv" else
                   "tab:orange" if summary[k]["network"] == "teacher" else
                   "tab:red" if k == "real_scratch" else "tab:blue" for k in labels]
        if min(means) > 0 and max(means) > 8 * min(means):
            ax.set_yscale("log")  # a zero-shot teacher far off: keep the others readable
            ax.yaxis.set_major_formatter(matplotlib.ticker.ScalarFormatter())
            ax.yaxis.set_minor_formatter(matplotlib.ticker.FuncFormatter(
                lambda v, _: f"{v:g}" if f"{v:g}"[0] in "235" else ""))
            name += " (log scale)"
        ax.bar(range(len(labels)), means, yerr=stds, capsize=3, color=colours)
        for i, k in enumerate(labels):
            vals = [m["scores"][c] for m in rows[k]["models"]]
            ax.plot([i] * len(vals), vals, "k.", markersize=3)
        ax.axhline(cv[c]["mean"] * (0.70 if c == "fde_m" else 1.0), color="k", ls="--", lw=0.8,
                   label="0.70 × CV" if c == "fde_m" else "CV")
        if ax.get_yscale() == "log":
            ax.set_ylim(min(1.0, 0.5 * min(means)), 1.6 * max(means))
        ax.set_xticks(range(len(labels)))
        ax.set_xticklabels(labels, rotation=35, ha="right", fontsize=8)
        ax.set_ylabel(name)
        ax.legend(fontsize=8)
        ax.grid(axis="y", alpha=0.3)
    fig.suptitle(f"NGSIM US-101 held-out vehicles ({test['samples']} windows): mean over seeds, "
                 "error bar = std, dots = models", fontsize=9)
    fig.tight_layout()
    fig.savefig(prefix + ".png", dpi=130)
    print(f"wrote {prefix}.md, {prefix}.json, {prefix}.png")


if __name__ == "__main__":
    main()
