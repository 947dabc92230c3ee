#!/usr/bin/python3
"""How much of the target's plan effect a history-only predictor can know, from counterfactual runs of the same
scenes under each value of a hidden per-episode draw (e.g. av_response.target_response fixed to yield, contest,
none in turn, each with its probability).

usage: plan_effect_bound.py RUN=WEIGHT [RUN=WEIGHT ...]

Each RUN is an `iaplan counterfactual --out` directory; all must score the same scenes with the same seed and
policy (their drivers before the branching instant, hence the scenes' histories and candidates, are equal). For
every candidate pair (i, j) of a scene completed in every run, the true plan difference (mean distance between
the target's true paths under i and under j, as summary.json's sensitivity) is D_k in run k. With the hidden
draw k taken with probability w_k, the best a predictor that sees only the history can do is the weighted mean
E = sum_k w_k D_k (the draw independent of the history); over the pairs and the draw, its Pearson r with the truth is sqrt(var E / var D), the largest
any such predictor reaches in expectation, and its least-squares slope (predicted on true) is r^2. Prints both,
the pairs used and each run's mean true difference. A run of the config itself draws one value per scene, so the r
a model reaches there varies with the draw: the script also gives the 5-95 % range of E's r over 2 000 such draws
(a fixed generator seed, so the output is reproducible).
"""
import csv
import json
import os
import sys

import numpy as np


def fail(msg):
    print(f"plan_effect_bound.py: {msg}", file=sys.stderr)
    sys.exit(2)


def read_run(run):
    meta_path = os.path.join(run, "branches", "meta.json")
    csv_path = os.path.join(run, "branches.csv")
    for p in (meta_path, csv_path, os.path.join(run, "branches", "samples.f32")):
        if not os.path.exists(p):
            fail(f"{run}: missing {p} (not an `iaplan counterfactual --out` directory)")
    meta = json.load(open(meta_path))
    fields = {f["name"]: f for f in meta["fields"]}
    if "target_future" not in fields:
        fail(f"{meta_path}: no target_future field")
    n, width = meta["samples"], meta["record_floats"]
    rec = np.fromfile(os.path.join(run, "branches", "samples.f32"), dtype=np.float32)
    if rec.size != n * width:
        fail(f"{run}/branches/samples.f32: {rec.size} floats, meta.json says {n} x {width}")
    rec = rec.reshape(n, width)
    off = fields["target_future"]["offset"]
    fut = rec[:, off:off + 50].reshape(n, 25, 2).astype(np.float64)
    # The records are, per scene in scene order, the driven motion then every completed candidate in plan
    # order: the rows of one model in branches.csv with status ok give that order.
    rows = list(csv.DictReader(open(csv_path)))
    if not rows:
        fail(f"{csv_path}: no rows")
    for col in ("scene", "plan", "model", "status"):
        if col not in rows[0]:
            fail(f"{csv_path}: no column '{col}'")
    model = rows[0]["model"]
    paths, k = {}, 0
    for r in rows:
        if r["model"] != model or r["status"] != "ok":
            continue
        if k >= n:
            fail(f"{run}: branches.csv lists more completed branches than the {n} records")
        paths[(int(r["scene"]), int(r["plan"]))] = fut[k]
        k += 1
    if k != n:
        fail(f"{run}: branches.csv lists {k} completed branches, the data set holds {n} records")
    return paths


def main(argv):
    if len(argv) < 2:
        fail("usage: plan_effect_bound.py RUN=WEIGHT [RUN=WEIGHT ...]")
    runs, weights = [], []
    for a in argv[1:]:
        if "=" not in a:
            fail(f"'{a}': expected RUN=WEIGHT")
        run, w = a.rsplit("=", 1)
        try:
            w = float(w)
        except ValueError:
            fail(f"'{a}': weight '{w}' is not a number")
        if not w >= 0:
            fail(f"'{a}': weight must be >= 0")
        runs.append(run)
        weights.append(w)
    wsum = sum(weights)
    if not wsum > 0:
        fail("the weights sum to 0")
    w = np.array(weights) / wsum
    data = [read_run(r) for r in runs]
    keys = set(data[0])
    for d in data[1:]:
        keys &= set(d)
    by_scene = {}
    for s, p in keys:
        if p > 0:  # candidates only (plan 0 is the driven motion)
            by_scene.setdefault(s, []).append(p)
    D, scene_of = [], []
    for s in sorted(by_scene):
        plans = sorted(by_scene[s])
        for a in range(len(plans)):
            for b in range(a + 1, len(plans)):
                D.append([np.linalg.norm(d[(s, plans[a])] - d[(s, plans[b])], axis=1).mean() for d in data])
                scene_of.append(s)
    if len(D) < 2:
        fail("fewer than two candidate pairs completed in every run")
    D = np.array(D)  # (pairs, runs)
    E = D @ w
    mean_t = (D * w).sum() / len(D)
    var_t = ((D - mean_t) ** 2 * w).sum() / len(D)
    var_e = ((E - mean_t) ** 2).mean()
    r2 = var_e / var_t if var_t > 0 else float("nan")
    print(f"pairs completed in every run: {len(D)} in {len(by_scene)} scenes")
    for run, wk, col in zip(runs, w, D.T):
        print(f"  {run}: weight {wk:.3f}, mean true difference {col.mean():.3f} m")
    print(f"best history-only predictor: r {np.sqrt(r2):.3f}, slope {r2:.3f} (predicted on true), "
          f"mean true difference {mean_t:.3f} m")
    scenes = sorted(by_scene)
    index = np.searchsorted(scenes, np.array(scene_of))
    rng = np.random.default_rng(1)
    rs = []
    for _ in range(2000):
        drawn = rng.choice(len(runs), size=len(scenes), p=w)[index]
        truth = D[np.arange(len(D)), drawn]
        if truth.std() > 0 and E.std() > 0:
            rs.append(np.corrcoef(E, truth)[0, 1])
    if rs:
        lo, hi = np.percentile(rs, [5, 95])
        print(f"one draw per scene: its r {lo:.3f}-{hi:.3f} (5-95 % of 2000 draws)")


if __name__ == "__main__":
    main(sys.argv)
