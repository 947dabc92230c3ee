#!/usr/bin/env python3
"""The table of scripts/student_levers.sh: every network of the compare-predictors runs OUT/cmp/<RUN>/table.json
(the first run's teacher, baselines and recipes; the students of the others), mean ± std over seeds of the
AV–HDV test ADE/FDE and of the counterfactual scores, and whether the student meets issue 18's target
(slope >= 0.6 and r >= 0.7 on the branches, every seed below the teacher, HAI and CTF in test ADE and FDE).

    python3 scripts/student_levers_table.py OUT RUN [RUN ...] > table.md
"""
import json
import statistics
import sys
from pathlib import Path

COLUMNS = [("ade_m", "ADE [m]"), ("fde_m", "FDE [m]"), ("cf_ade_m", "what-if ADE [m]"),
           ("cf_fde_m", "what-if FDE [m]"), ("cf_sensitivity_r", "r"), ("cf_sensitivity_slope", "slope")]


def cell(values):
    """mean ± sample std (min–max), or the one value."""
    values = [v for v in values if v is not None]
    if not values:
        return "–"
    if len(values) == 1:
        return f"{values[0]:.3f}"
    return (f"{statistics.mean(values):.3f} ± {statistics.stdev(values):.3f} "
            f"({min(values):.3f}–{max(values):.3f})")


def rows_of(run_dir, first):
    """(label, [scores per seed]) for each network of one run; the teacher and baselines only from the first."""
    table = json.loads((run_dir / "table.json").read_text())
    rows = {}
    for model in table["models"]:
        network = model["network"]
        if not first and network not in ("student",):
            continue
        rows.setdefault(model["label"], []).append(model["scores"])
    return rows


def main():
    out = Path(sys.argv[1])
    runs = sys.argv[2:]
    rows = {}
    for i, run in enumerate(runs):
        run_dir = out / "cmp" / run
        if not (run_dir / "table.json").exists():
            print(f"(missing: {run_dir}/table.json)", file=sys.stderr)
            continue
        for label, scores in rows_of(run_dir, i == 0).items():
            rows[label] = scores
    print("| network | models | " + " | ".join(name for _, name in COLUMNS) + " | target |")
    print("|---|---:|" + "---:|" * len(COLUMNS) + "---|")
    reference = {k: rows[k] for k in ("teacher", "hai", "ctf") if k in rows}
    for label, scores in rows.items():
        cells = [cell([s.get(key) for s in scores]) for key, _ in COLUMNS]
        target = ""
        if label.startswith("student"):
            target = "met" if meets_target(scores, reference) else "not met"
        print(f"| {label} | {len(scores)} | " + " | ".join(cells) + f" | {target} |")


def meets_target(scores, reference):
    """Every seed: slope >= 0.6, r >= 0.7, ADE and FDE below the mean of the teacher, HAI and CTF."""
    for s in scores:
        if (s.get("cf_sensitivity_slope") or 0.0) < 0.6 or (s.get("cf_sensitivity_r") or 0.0) < 0.7:
            return False
        for ref in reference.values():
            for key in ("ade_m", "fde_m"):
                if s[key] >= statistics.mean(r[key] for r in ref):
                    return False
    return True


if __name__ == "__main__":
    main()
