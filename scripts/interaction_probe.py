#!/usr/bin/python3
"""How much of the target's future does the ego's future explain? A data diagnostic for predictor datasets.

For every window of an `iaplan dataset` directory it takes each vehicle's deviation from its constant-velocity
extrapolation over the 5 s future (from the last history velocity) and fits, by ridge regression on a training
half of the episodes, the target's deviation at the horizon's end (longitudinal and lateral) from

  * the histories only (what a no-plan model can know, linearly), and
  * the histories plus the ego's future deviation (what a plan input adds),

then reports R² on the other half. The difference is the share of the target's future that only the plan
input can explain, in a linear model: an upper bound on nothing, but a fast check that a data set carries
interaction before spending an hour of training on it (docs/results.md, issue 8).

  /usr/bin/python3 scripts/interaction_probe.py DATASET_DIR [--logs RUN_DIR...] [--json OUT]

With --logs (the `iaplan generate` runs the data set was built from) the figures are also given per encounter
kind (swap, merge, follow, cut_in).
"""
import argparse
import json
import sys
from pathlib import Path

import numpy as np


def field(records, meta, name):
    for f in meta["fields"]:
        if f["name"] == name:
            size = int(np.prod(f["shape"]))
            return records[:, f["offset"]:f["offset"] + size].reshape((-1, *f["shape"]))
    sys.exit(f"error: {meta['_path']}: no field '{name}' in 'fields' (not an iaplan dataset?)")


def load(directory):
    path = Path(directory) / "meta.json"
    try:
        meta = json.loads(path.read_text())
    except (OSError, ValueError) as e:
        sys.exit(f"error: cannot read '{path}': {e}")
    if meta.get("format") != "iaplan-dataset":
        sys.exit(f"error: '{path}': format is {meta.get('format')!r}, expected 'iaplan-dataset'")
    meta["_path"] = str(path)
    raw = np.fromfile(Path(directory) / "samples.f32", dtype="<f4")
    n = int(meta["samples"])
    width = int(meta["record_floats"])
    if raw.size != n * width:
        sys.exit(f"error: '{directory}/samples.f32' holds {raw.size} floats, meta.json says {n} x {width}")
    return meta, raw.reshape(n, width).astype(np.float64)


def r2(y, yhat):
    return 1.0 - np.sum((y - yhat) ** 2) / max(np.sum((y - y.mean()) ** 2), 1e-12)


def ridge(x_train, y_train, x_test, lam=1e-2):
    mu, sd = x_train.mean(0), x_train.std(0) + 1e-9
    a, b = (x_train - mu) / sd, (x_test - mu) / sd
    a = np.hstack([a, np.ones((len(a), 1))])
    b = np.hstack([b, np.ones((len(b), 1))])
    w = np.linalg.solve(a.T @ a + lam * len(a) * np.eye(a.shape[1]), a.T @ y_train)
    return b @ w


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("data", help="an `iaplan dataset` directory (meta.json + samples.f32)")
    p.add_argument("--logs", nargs="*", default=[], help="generate run directories, for figures per encounter kind")
    p.add_argument("--json", help="write the figures to this file as well")
    args = p.parse_args()
    meta, rec = load(args.data)
    step = float(meta["step_s"])
    eh, th = field(rec, meta, "ego_history"), field(rec, meta, "target_history")
    ef, tf = field(rec, meta, "ego_future"), field(rec, meta, "target_future")
    episode = field(rec, meta, "meta")[:, 0]
    t = step * np.arange(1, ef.shape[1] + 1)

    def deviation(hist, fut):
        cv = hist[:, -1, None, 0:2] + hist[:, -1, None, 2:4] * t[None, :, None]
        return fut - cv

    ego_dev, target_dev = deviation(eh, ef), deviation(th, tf)
    rel = th[:, :, 0:2] - eh[:, :, 0:2]
    hist_x = np.hstack([eh[:, :, 1:4].reshape(len(rec), -1), th[:, :, 1:4].reshape(len(rec), -1),
                        rel.reshape(len(rec), -1)])
    plan_x = np.hstack([hist_x, ego_dev.reshape(len(rec), -1)])
    train = (episode.astype(np.int64) % 2) == 0
    test = ~train

    def figures(rows):
        res = {"windows": int(rows.sum())}
        for k, axis in ((0, "longitudinal"), (1, "lateral")):
            y = target_dev[:, -1, k]
            a, b = train & rows, test & rows
            if a.sum() < 50 or b.sum() < 50:
                return res
            base = r2(y[b], ridge(hist_x[a], y[a], hist_x[b]))
            full = r2(y[b], ridge(plan_x[a], y[a], plan_x[b]))
            res[axis] = {"r2_histories": round(base, 4), "r2_with_ego_future": round(full, 4),
                         "r2_added_by_plan": round(full - base, 4),
                         "target_deviation_rms_m": round(float(np.sqrt(np.mean(y[rows] ** 2))), 3)}
        return res

    out = {"data": str(args.data), "test_windows": int(test.sum())}
    out.update(figures(np.ones(len(rec), dtype=bool)))
    if args.logs:
        kinds = {}
        for run in args.logs:
            path = Path(run) / "manifest.json"
            try:
                for e in json.loads(path.read_text())["episodes"]:
                    kinds[e["name"]] = e.get("summary", {}).get("kind", "?")
            except (OSError, ValueError, KeyError) as e:
                sys.exit(f"error: cannot read the episodes of '{path}': {e}")
        names = [e["name"] for e in meta["episodes"]]
        kind = np.array([kinds.get(names[int(i)], "?") for i in episode])
        out["by_kind"] = {k: figures(kind == k) for k in sorted(set(kind))}
    moves = np.abs(ef[:, -1, 1] - eh[:, -1, 1]) > 1.5
    lateral_at_t0 = np.abs(eh[:, -1, 3]) > 0.2
    out["ego_moves_sideways_share"] = round(float(moves.mean()), 4)
    out["of_which_already_moving_at_t0"] = round(float((moves & lateral_at_t0).sum() / max(moves.sum(), 1)), 4)
    out["ego_cv_ade_m"] = round(float(np.mean(np.linalg.norm(ego_dev, axis=2))), 3)
    out["target_cv_ade_m"] = round(float(np.mean(np.linalg.norm(target_dev, axis=2))), 3)
    text = json.dumps(out, indent=2)
    print(text)
    if args.json:
        Path(args.json).write_text(text + "\n")


if __name__ == "__main__":
    main()
