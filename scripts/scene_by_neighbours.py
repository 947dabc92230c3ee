#!/usr/bin/env python3
"""Prediction error by the number of the target's neighbours present in a data set's windows (issue 20).

Splits the windows of DATA (format version 2, docs/dataset_format.md) by how many neighbour slots are present
now (0, 1, 2, 3, >= 4), writes each group as a data set under OUT/, runs `iaplan evaluate` on each with the
given models (constant velocity is always included), and writes OUT/by_neighbours.md, .json and .png: FDE
and FDE / CV per group and model. Models whose names share a prefix before a trailing seed digit
("pair1", "pair2") are averaged in the figure.

Usage: scene_by_neighbours.py --iaplan BIN --data DIR --out DIR --model NAME=FILE [--model ...] [--title T]
Runs under /usr/bin/python3 (Debian's numpy and matplotlib).
"""
import argparse
import json
import os
import re
import subprocess
import sys

import numpy as np

GROUPS = [("0", 0, 0), ("1", 1, 1), ("2", 2, 2), ("3", 3, 3), ("4+", 4, 99)]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--iaplan", required=True)
    ap.add_argument("--data", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--model", action="append", required=True)
    ap.add_argument("--title", default="")
    a = ap.parse_args()
    meta_path = os.path.join(a.data, "meta.json")
    meta = json.load(open(meta_path))
    if meta.get("version") != 2:
        sys.exit(f"scene_by_neighbours.py: {meta_path}: version {meta.get('version')}, expected 2 (neighbour fields)")
    floats = meta["record_floats"]
    fields = {f["name"]: f for f in meta["fields"]}
    records = np.fromfile(os.path.join(a.data, "samples.f32"), dtype="<f4").reshape(-1, floats)
    valid = fields["neighbour_valid"]
    k, h = valid["shape"]
    present = (records[:, valid["offset"]:valid["offset"] + k * h].reshape(-1, k, h)[:, :, h - 1] > 0.5).sum(1)
    os.makedirs(a.out, exist_ok=True)
    results = {}
    for name, lo, hi in GROUPS:
        rows = np.flatnonzero((present >= lo) & (present <= hi))
        if rows.size == 0:
            continue
        d = os.path.join(a.out, "neighbours_" + name.replace("+", "plus"))
        os.makedirs(d, exist_ok=True)
        records[rows].astype("<f4").tofile(os.path.join(d, "samples.f32.part"))
        os.replace(os.path.join(d, "samples.f32.part"), os.path.join(d, "samples.f32"))
        m = dict(meta)
        m["samples"] = int(rows.size)
        m["episodes"] = [{"name": "neighbours_" + name, "first_sample": 0, "samples": int(rows.size), "kind": "subset"}]
        m["created_by"] = f"scene_by_neighbours.py: windows of {a.data} with {name} neighbours present"
        with open(os.path.join(d, "meta.json.part"), "w") as f:
            json.dump(m, f, indent=1)
        os.replace(os.path.join(d, "meta.json.part"), os.path.join(d, "meta.json"))
        cmd = [a.iaplan, "evaluate", "--data", d, "--json", os.path.join(d, "eval.json")]
        for spec in a.model:
            cmd += ["--model", spec]
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
        results[name] = json.load(open(os.path.join(d, "eval.json")))["models"]
    names = [s.split("=", 1)[0] for s in a.model]
    lines = ["| neighbours present | windows | CV FDE [m] | " + " | ".join(f"{n} FDE [m] (/CV)" for n in names) + " |",
             "|---|---:|---:|" + "---:|" * len(names)]
    for g, models in results.items():
        cv = models["constant_velocity"]["fde_m"]
        cells = [f"{models[n]['fde_m']:.2f} ({models[n]['fde_m'] / cv:.2f})" for n in names]
        lines.append(f"| {g} | {models['constant_velocity']['samples']} | {cv:.2f} | " + " | ".join(cells) + " |")
    open(os.path.join(a.out, "by_neighbours.md"), "w").write("\n".join(lines) + "\n")
    json.dump(results, open(os.path.join(a.out, "by_neighbours.json"), "w"), indent=1)
    print("\n".join(lines))

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    families = {}
    for n in names:
        families.setdefault(re.sub(r"\d+$", "", n), []).append(n)
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
    groups = list(results)
    x = np.arange(len(groups))
    counts = [results[g]["constant_velocity"]["samples"] for g in groups]
    ax1.bar(x, counts, color="0.6")
    ax1.set_xticks(x, groups)
    ax1.set_xlabel("neighbours of the target present (besides the partner)")
    ax1.set_ylabel("windows")
    ax1.set_title("windows per number of neighbours")
    for fam, members in families.items():
        ratio = [np.mean([results[g][m]["fde_m"] / results[g]["constant_velocity"]["fde_m"] for m in members])
                 for g in groups]
        ax2.plot(x, ratio, marker="o", label=f"{fam} ({len(members)} seeds)")
    ax2.axhline(0.70, color="k", ls=":", lw=1, label="target 0.70")
    ax2.set_xticks(x, groups)
    ax2.set_xlabel("neighbours of the target present (besides the partner)")
    ax2.set_ylabel("FDE / constant velocity")
    ax2.set_title(a.title or "FDE relative to constant velocity")
    ax2.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(a.out, "by_neighbours.png"), dpi=110)


if __name__ == "__main__":
    main()
