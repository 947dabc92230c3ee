#!/usr/bin/python3
"""The sim-to-real models scored per partner relation of the held-out NGSIM windows.

`import-ngsim --mode all` pairs each vehicle with its most relevant neighbour, and every episode records how
(`relation` in its manifest summary: leader, target_lane, adjacent, follower). What the partner's future
tells about the target differs between them (a leader's future nearly fixes a follower's speed; a vehicle
in the next lane says little), and in a sample of the vehicles the real leader is often missing. This
scores every model of the compare-predictors tables on the test windows of each relation (datasets built
with `iaplan dataset --where relation=R`), so the overall table can be read per kind of pair.

Usage: /usr/bin/python3 scripts/sim_to_real_by_relation.py --iaplan BIN --out PREFIX
           --data RELATION=DATASET_DIR [--data ...] COMPARE_DIR [COMPARE_DIR ...]
Writes PREFIX.md and PREFIX.json: per relation and model label, ADE, FDE and RMSE at 5 s as mean ± std over
seeds, FDE / CV, and each label's change against real_scratch.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile


def stats(values):
    n = len(values)
    mean = sum(values) / n
    std = (sum((v - mean) ** 2 for v in values) / (n - 1)) ** 0.5 if n > 1 else 0.0
    return {"n": n, "mean": mean, "std": std}


def cell(s):
    return f"{s['mean']:.2f}" if s["n"] == 1 else f"{s['mean']:.2f} ± {s['std']:.2f}"


def models_of(dirs):
    """label → [(name, file)] over the tables (a label of several tables is kept from the first)."""
    out, origin = {}, {}
    for d in dirs:
        path = os.path.join(d, "table.json")
        try:
            with open(path) as f:
                table = json.load(f)
        except (OSError, ValueError) as e:
            sys.exit(f"{path}: cannot read the compare-predictors table: {e}")
        for m in table["models"]:
            label, file = m["label"], m.get("file", "")
            if m["network"] in ("cv", "ca") or not file:
                continue
            if origin.setdefault(label, d) != d:
                continue
            if not os.path.isabs(file):
                file = os.path.join(d, file) if os.path.exists(os.path.join(d, file)) else file
            out.setdefault(label, []).append((f"{label}__seed{m['seed']}", file))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--iaplan", required=True, help="the iaplan binary")
    ap.add_argument("--out", required=True, help="output prefix (PREFIX.md, PREFIX.json)")
    ap.add_argument("--data", action="append", required=True, help="RELATION=DATASET_DIR, repeatable")
    ap.add_argument("tables", nargs="+", help="compare-predictors output directories")
    a = ap.parse_args()
    relations = []
    for d in a.data:
        rel, sep, path = d.partition("=")
        if not sep or not rel or not path:
            sys.exit(f"--data '{d}': expected RELATION=DATASET_DIR")
        if not os.path.isfile(os.path.join(path, "meta.json")):
            sys.exit(f"--data '{d}': no dataset at {path} (meta.json missing)")
        relations.append((rel, path))
    labels = models_of(a.tables)
    if not labels:
        sys.exit(f"no trained model in {', '.join(a.tables)}")
    result = {}
    for rel, path in relations:
        with tempfile.TemporaryDirectory() as tmp:
            out = os.path.join(tmp, "eval.json")
            cmd = [a.iaplan, "evaluate", "--data", path, "--json", out, "--threads", "1"]
            for models in labels.values():
                for name, file in models:
                    cmd += ["--model", f"{name}={file}"]
            done = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
            if done.returncode != 0:
                sys.exit(f"iaplan evaluate on {path} failed ({done.returncode}): {done.stderr.strip()}")
            with open(out) as f:
                scores = json.load(f)["models"]
        rows = {}
        for label, models in labels.items():
            per = [scores[name] for name, _ in models]
            rows[label] = {"ade_m": stats([p["ade_m"] for p in per]), "fde_m": stats([p["fde_m"] for p in per]),
                           "rmse_5s_m": stats([p["rmse_at_s"]["5"] for p in per])}
        cv = scores["constant_velocity"]
        rows["cv"] = {"ade_m": stats([cv["ade_m"]]), "fde_m": stats([cv["fde_m"]]),
                      "rmse_5s_m": stats([cv["rmse_at_s"]["5"]])}
        result[rel] = {"samples": cv["samples"], "dataset": path, "models": rows}

    lines = ["Held-out NGSIM windows by the partner's relation to the target (`relation` of import-ngsim "
             "--mode all). Mean ± std over seeds.", ""]
    for rel, r in result.items():
        cv_fde = r["models"]["cv"]["fde_m"]["mean"]
        scratch = r["models"].get("real_scratch", {}).get("fde_m", {}).get("mean")
        lines += [f"### {rel}: {r['samples']} windows", "",
                  "| model | ADE [m] | FDE [m] | RMSE 5 s [m] | FDE / CV | FDE vs real_scratch |",
                  "|---|---:|---:|---:|---:|---:|"]
        for label, s in r["models"].items():
            vs = f"{100 * (s['fde_m']['mean'] - scratch) / scratch:+.1f} %" if scratch and label != "real_scratch" \
                and label != "cv" else ""
            lines.append(f"| {label} | {cell(s['ade_m'])} | {cell(s['fde_m'])} | {cell(s['rmse_5s_m'])} | "
                         f"{s['fde_m']['mean'] / cv_fde:.2f} | {vs} |")
        lines.append("")
    with open(a.out + ".md", "w") as f:
        f.write("\n".join(lines))
    with open(a.out + ".json", "w") as f:
        json.dump(result, f, indent=1)
    print("\n".join(lines))
    print(f"wrote {a.out}.md, {a.out}.json")


if __name__ == "__main__":
    main()
