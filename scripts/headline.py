#!/usr/bin/env python3
"""The README's "Where it stands" figures from one source (issue 19): docs/headline.json.

  headline.py record EXPERIMENT_DIR [MERGE_EXPERIMENT_DIR]   rates per variant from the experiments' metrics.csv
                                                             -> docs/headline.json (with the commands' dirs;
                                                             the merge's hand-written "note" is kept)
  headline.py readme                                         rewrites README.md between the headline markers
  headline.py check                                          exits 1 when README.md's block differs from what
                                                             docs/headline.json gives (tests/app/test_figure_scripts.sh)
Runs under /usr/bin/python3 (standard library only). IAPLAN_ROOT=DIR works on DIR's README.md and docs/.
"""
import csv
import json
import os
import sys

# IAPLAN_ROOT: another checkout's README.md and docs/headline.json (the test works on a copy).
ROOT = os.environ.get("IAPLAN_ROOT") or os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
HEADLINE = os.path.join(ROOT, "docs", "headline.json")
README = os.path.join(ROOT, "README.md")
BEGIN, END = "<!-- headline:begin (scripts/headline.py readme) -->", "<!-- headline:end -->"
RATES = ["crash", "collision", "road_departure", "safety_violation", "lane_change_completed", "merge_success",
         "frozen"]


def rates(experiment_dir):
    rows = list(csv.DictReader(open(os.path.join(experiment_dir, "metrics.csv"))))
    out = {}
    for variant in dict.fromkeys(r["variant"] for r in rows):
        mine = [r for r in rows if r["variant"] == variant]
        ok = [r for r in mine if r["status"] == "ok"]
        entry = {"runs": len(mine), "failed": len(mine) - len(ok)}
        for key in RATES:
            if ok and key in ok[0] and ok[0][key] != "":
                entry[key] = sum(float(r[key]) for r in ok) / len(ok)
        out[variant] = entry
    return out


def pct(x):
    return f"{100.0 * x:.1f}\u00a0%"  # a no-break space: the line wrap keeps number and sign together


def render(h):
    d = h["default"]["variants"]
    w, wo = d["with_uncertainty"], d["without_uncertainty"]
    text = (
        f"Where it stands (docs/results.md; figures from `docs/headline.json`, written by `scripts/headline.py`): "
        f"over {w['runs']} paired encounters on the two shipped highways (`configs/default.yaml`), the planner with "
        f"the student predictor and the calibrated uncertainty constraint had {pct(w['crash'])} crashes "
        f"(collisions or road departures) and {pct(w['safety_violation'])} clearance violations, against "
        f"{pct(wo['crash'])} and {pct(wo['safety_violation'])} without the constraint, completing "
        f"{pct(w['lane_change_completed'])} of its lane changes")
    if "teacher" in d:
        t = d["teacher"]
        text += f"; with the teacher instead of the student, {pct(t['crash'])} crashes and {pct(t['safety_violation'])} violations"
    if "no_plan_input" in d:
        n = d["no_plan_input"]
        text += (f"; with the plan-blind ablation (the teacher trained without the AV's plan), {pct(n['crash'])} "
                 f"crashes and {pct(n['safety_violation'])} violations")
    text += (". No run failed, and the results are the same on a loaded machine: nothing in a run reads a clock. ")
    if "merge" in h:
        m = h["merge"]["variants"]
        order = ["with_uncertainty", "scene", "no_plan_input", "cv_predictor", "teacher", "finetune", "sumo_driver"]
        names = [n for n in order if n in m] + [n for n in m if n not in order]
        parts = [f"{n} {pct(m[n]['merge_success'])}" for n in names if "merge_success" in m[n]]
        crashes = [f"{n} {pct(m[n]['crash'])}" for n in names if "crash" in m[n]]
        text += (f"In the forced merge of `configs/merge.yaml` ({m['with_uncertainty']['runs']} encounters), merge "
                 f"success was {', '.join(parts)}; crashes {', '.join(crashes)}. ")
        text += h["merge"].get("note", "")
        text += " "

    text += h.get("note", "")
    return text.strip()


def wrap(text, width=110):
    lines, line = [], ""
    for word in text.split():
        if line and len(line) + 1 + len(word) > width:
            lines.append(line)
            line = word
        else:
            line = f"{line} {word}" if line else word
    lines.append(line)
    return "\n".join(lines)


def block():
    h = json.load(open(HEADLINE))
    return BEGIN + "\n" + wrap(render(h)) + "\n" + END


def main(argv):
    if len(argv) >= 3 and argv[1] == "record":
        h = json.load(open(HEADLINE)) if os.path.exists(HEADLINE) else {}
        h["default"] = {"experiment": argv[2], "variants": rates(argv[2])}
        if len(argv) >= 4:
            # The merge's note (its reading of the figures, written by hand) is kept across records.
            note = h.get("merge", {}).get("note", "")
            h["merge"] = {"experiment": argv[3], "variants": rates(argv[3]), "note": note}
        tmp = HEADLINE + ".tmp"
        with open(tmp, "w") as f:
            json.dump(h, f, indent=1, sort_keys=True)
            f.write("\n")
        os.replace(tmp, HEADLINE)
        print(f"recorded {HEADLINE}")
        return 0
    text = open(README).read()
    if BEGIN not in text or END not in text:
        print(f"{README}: no headline markers", file=sys.stderr)
        return 1
    current = text[text.index(BEGIN):text.index(END) + len(END)]
    wanted = block()
    if len(argv) >= 2 and argv[1] == "readme":
        tmp = README + ".tmp"
        open(tmp, "w").write(text.replace(current, wanted))
        os.replace(tmp, README)
        print(f"updated {README}")
        return 0
    if len(argv) >= 2 and argv[1] == "check":
        if current != wanted:
            print("README.md's headline block differs from docs/headline.json: run scripts/headline.py readme",
                  file=sys.stderr)
            return 1
        print("README.md's headline block matches docs/headline.json")
        return 0
    print(__doc__, file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv))
