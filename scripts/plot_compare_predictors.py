#!/usr/bin/python3
"""Bar charts of `iaplan compare-predictors` (the paper's Figs. 9 and 11) from OUT/table.json.

fig9_networks.png: ADE and FDE per network and student-data size (teacher, HAI, fine-tuning, student by
default), bars = mean over the seeds, error bars = sample standard deviation, dots = the individual models.
fig11_student_vs_ctf.png: the same for the student (hint + distillation) and CTF (distillation alone).

Usage: /usr/bin/python3 scripts/plot_compare_predictors.py OUT [--fig9-networks teacher,hai,finetune,student]
       [--title TEXT]
Needs Debian's matplotlib (/usr/bin/python3).
"""
import argparse
import json
import os
import sys

import matplotlib
import matplotlib.ticker

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def load(out_dir):
    path = os.path.join(out_dir, "table.json")
    with open(path) as f:
        table = json.load(f)
    if table.get("format") != "iaplan-compare-predictors-table":
        sys.exit(f"{path}: not a compare-predictors table")
    return table


def values(table, network, size, column):
    """Every model's value of `column` for the network at `size` (size-independent networks match all)."""
    out = []
    for m in table["models"]:
        if m["network"] == network and (m["size"] is None or m["size"] == size) and column in m["scores"]:
            out.append(m["scores"][column])
    return out


def size_name(table, label):
    for z in table["sizes"]:
        if z["label"] == label:
            name = "all" if label == "all" else f"{label} × teacher set"
            return f"{name}\n{z['samples']} samples" + (" (capped)" if z["capped"] else "")
    return label


def bar_chart(table, networks, path, title):
    networks = [n for n in networks if n in table["networks"]]
    sizes = [z["label"] for z in table["sizes"]]
    fig, axes = plt.subplots(1, 2, figsize=(5.2 + 1.6 * len(sizes) * len(networks) / 2, 4.2))
    width = 0.8 / max(len(networks), 1)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for ax, column, name in zip(axes, ["ade_m", "fde_m"], ["ADE [m]", "FDE [m]"]):
        shown = [v for n in networks for z in sizes for v in values(table, n, z, column)]
        if shown and min(shown) > 0 and max(shown) > 8 * min(shown):
            ax.set_yscale("log")  # one network far off (e.g. a zero-shot teacher): keep the others readable
            ax.yaxis.set_major_formatter(matplotlib.ticker.ScalarFormatter())
            ax.yaxis.set_minor_formatter(matplotlib.ticker.FuncFormatter(
                lambda v, _: f"{v:g}" if f"{v:g}"[0] in "235" else ""))
            name += " (log scale)"
        for k, network in enumerate(networks):
            for i, size in enumerate(sizes):
                v = values(table, network, size, column)
                if not v:
                    continue
                mean = sum(v) / len(v)
                std = (sum((x - mean) ** 2 for x in v) / (len(v) - 1)) ** 0.5 if len(v) > 1 else 0.0
                x = i + (k - (len(networks) - 1) / 2) * width
                ax.bar(x, mean, width * 0.92, yerr=std if len(v) > 1 else None, capsize=3,
                       color=colours[k % len(colours)], label=table["labels"].get(network, network) if i == 0 else None)
                ax.plot([x] * len(v), v, "k.", markersize=3)
        if ax.get_yscale() == "log":
            ax.set_ylim(min(1.0, 0.5 * min(shown)), 1.6 * max(shown))
        ax.set_xticks(range(len(sizes)))
        ax.set_xticklabels([size_name(table, s) for s in sizes], fontsize=8)
        ax.set_ylabel(name)
        ax.set_xlabel("student training data")
        ax.grid(axis="y", alpha=0.3)
    axes[0].legend(fontsize=8)
    seeds = max((m["seed"] for m in table["models"]), default=0)
    fig.suptitle(f"{title}\nmean over {seeds} seeds, error bar = std, dots = models; "
                 f"test set {table['test']['samples']} samples", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
    print(f"wrote {path}")


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("out", help="compare-predictors output directory (holds table.json)")
    p.add_argument("--fig9-networks", default="teacher,hai,finetune,student")
    p.add_argument("--title", default="")
    a = p.parse_args()
    table = load(a.out)
    bar_chart(table, a.fig9_networks.split(","), os.path.join(a.out, "fig9_networks.png"),
              a.title or "Prediction error per network (cf. the paper's Fig. 9)")
    bar_chart(table, ["student", "ctf"], os.path.join(a.out, "fig11_student_vs_ctf.png"),
              (a.title + ": " if a.title else "") + "hint + distillation vs distillation alone (cf. Fig. 11)")


if __name__ == "__main__":
    main()
