#!/usr/bin/env python3
"""Prediction error by the target's surroundings in a data set's windows (issue 20).

Splits the windows of DATA (format version 2, docs/dataset_format.md) into groups, writes each group as a data
set under OUT/, runs `iaplan evaluate` on each with the given models (constant velocity is always included),
and writes OUT/by_<split>.md, .json and .png: FDE and FDE / CV per group and model. Models whose names share a
prefix before a trailing seed digit ("pair1", "pair2") are averaged in the figure (the .md has each model).

--split neighbours (default): by how many neighbour slots are present now (0, 1, 2, 3, >= 4).
--split leader: by whether the target has a leader in range now: the partner (ego) when it is in the target's
  lane (meta's lane indices) and ahead within 60 m, or a present neighbour ahead within 60 m whose lateral
  offset from the target is under half a lane (--lane-width-m, default 3.5).

Usage: scene_by_neighbours.py --iaplan BIN --data DIR --out DIR --model NAME=FILE [--model ...] [--title T]
                              [--split neighbours|leader] [--lane-width-m W]
Runs under /usr/bin/python3 (Debian's numpy and matplotlib).
"""
import argparse
import json
import os
import re
import subprocess
import sys

import numpy as np

NEIGHBOUR_GROUPS = [("0", 0, 0), ("1", 1, 1), ("2", 2, 2), ("3", 3, 3), ("4+", 4, 99)]
LEADER_RANGE_M = 60.0  # kNeighbourRange_m: the range select_neighbours looks in


def leader_in_range(records, fields, lane_width_m):
    """Per window: does the target have a leader within LEADER_RANGE_M now (partner or neighbour)?"""
    def field(name):
        f = fields[name]
        return records[:, f["offset"]:f["offset"] + int(np.prod(f["shape"]))].reshape(-1, *f["shape"])
    target_now = field("target_history")[:, -1, :]
    ego_now = field("ego_history")[:, -1, :]
    meta = field("meta")
    ahead = ego_now[:, 0] - target_now[:, 0]
    partner = (np.rint(meta[:, 2]) == np.rint(meta[:, 3])) & (ahead > 0) & (ahead <= LEADER_RANGE_M)
    nb = field("neighbour_history")[:, :, -1, :]
    present = field("neighbour_valid")[:, :, -1] > 0.5
    ds = nb[:, :, 0] - target_now[:, None, 0]
    dd = np.abs(nb[:, :, 1] - target_now[:, None, 1])
    neighbour = (present & (ds > 0) & (ds <= LEADER_RANGE_M) & (dd < 0.5 * lane_width_m)).any(1)
    return partner | neighbour


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--iaplan", required=True)
    ap.add_argument("--data", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--model", action="append", required=True)
    ap.add_argument("--title", default="")
    ap.add_argument("--split", choices=["neighbours", "leader"], default="neighbours")
    ap.add_argument("--lane-width-m", type=float, default=3.5)
    a = ap.parse_args()
    if not a.lane_width_m > 0:
        sys.exit(f"scene_by_neighbours.py: --lane-width-m {a.lane_width_m}: expected a width > 0")
    meta_path = os.path.join(a.data, "meta.json")
    meta = json.load(open(meta_path))
    if meta.get("version") != 2:
        sys.exit(f"scene_by_neighbours.py: {meta_path}: version {meta.get('version')}, expected 2 (neighbour fields)")
    floats = meta["record_floats"]
    fields = {f["name"]: f for f in meta["fields"]}
    records = np.fromfile(os.path.join(a.data, "samples.f32"), dtype="<f4").reshape(-1, floats)
    valid = fields["neighbour_valid"]
    k, h = valid["shape"]
    if a.split == "neighbours":
        present = (records[:, valid["offset"]:valid["offset"] + k * h].reshape(-1, k, h)[:, :, h - 1] > 0.5).sum(1)
        groups = [(name, (present >= lo) & (present <= hi)) for name, lo, hi in NEIGHBOUR_GROUPS]
        axis_label = "neighbours of the target present (besides the partner)"
    else:
        lead = leader_in_range(records, fields, a.lane_width_m)
        groups = [("leader", lead), ("no leader", ~lead)]
        axis_label = f"the target's leader within {LEADER_RANGE_M:.0f} m"
    os.makedirs(a.out, exist_ok=True)
    results = {}
    for name, selected in groups:
        rows = np.flatnonzero(selected)
        if rows.size == 0:
            continue
        d = os.path.join(a.out, a.split + "_" + name.replace("+", "plus").replace(" ", "_"))
        os.makedirs(d, exist_ok=True)
        records[rows].astype("<f4").tofile(os.path.join(d, "samples.f32.part"))
        os.replace(os.path.join(d, "samples.f32.part"), os.path.join(d, "samples.f32"))
        m = dict(meta)
        m["samples"] = int(rows.size)
        m["episodes"] = [{"name": a.split + "_" + name, "first_sample": 0, "samples": int(rows.size), "kind": "subset"}]
        m["created_by"] = f"scene_by_neighbours.py: windows of {a.data}, {a.split} group {name}"
        with open(os.path.join(d, "meta.json.part"), "w") as f:
            json.dump(m, f, indent=1)
        os.replace(os.path.join(d, "meta.json.part"), os.path.join(d, "meta.json"))
        cmd = [a.iaplan, "evaluate", "--data", d, "--json", os.path.join(d, "eval.json")]
        for spec in a.model:
            cmd += ["--model", spec]
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
        results[name] = json.load(open(os.path.join(d, "eval.json")))["models"]
    names = [s.split("=", 1)[0] for s in a.model]
    lines = [f"| {a.split} | windows | CV FDE [m] | " + " | ".join(f"{n} FDE [m] (/CV)" for n in names) + " |",
             "|---|---:|---:|" + "---:|" * len(names)]
    for g, models in results.items():
        cv = models["constant_velocity"]["fde_m"]
        cells = [f"{models[n]['fde_m']:.2f} ({models[n]['fde_m'] / cv:.2f})" for n in names]
        lines.append(f"| {g} | {models['constant_velocity']['samples']} | {cv:.2f} | " + " | ".join(cells) + " |")
    stem = os.path.join(a.out, "by_" + a.split)
    write_atomic(stem + ".md", "\n".join(lines) + "\n")
    write_atomic(stem + ".json", json.dumps(results, indent=1))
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
    ax1.set_xlabel(axis_label)
    ax1.set_ylabel("windows")
    ax1.set_title("windows per group")
    for fam, members in families.items():
        ratio = [np.mean([results[g][m]["fde_m"] / results[g]["constant_velocity"]["fde_m"] for m in members])
                 for g in groups]
        ax2.plot(x, ratio, marker="o", label=f"{fam} ({len(members)} seeds)")
    ax2.axhline(0.70, color="k", ls=":", lw=1, label="target 0.70 (all windows)")
    if a.split == "leader":
        ax2.axhline(0.75, color="k", ls="--", lw=1, label="target 0.75 (no leader)")
    ax2.set_xticks(x, groups)
    ax2.set_xlabel(axis_label)
    ax2.set_ylabel("FDE / constant velocity")
    ax2.set_title(a.title or "FDE relative to constant velocity")
    ax2.legend()
    fig.tight_layout()
    fig.savefig(stem + ".part.png", dpi=110)
    os.replace(stem + ".part.png", stem + ".png")


def write_atomic(path, text):
    with open(path + ".part", "w") as f:
        f.write(text)
    os.replace(path + ".part", path)


if __name__ == "__main__":
    main()
