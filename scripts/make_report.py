#!/usr/bin/python3
"""The report of a scripts/reproduce.sh run: DIR/report.md and DIR/summary.json.

Usage: /usr/bin/python3 scripts/make_report.py DIR [--scale NAME] [--wall-s S] [--command TEXT]

DIR is the output folder of reproduce.sh, or of one `iaplan experiment` (scripts/main.sh): then report.md holds
its summary.md and the figures of DIR/figures, and summary.json its per-variant rates. report.md holds the
teacher against its no-plan ablation over training seeds on the HDV-HDV test split (plan_input/seed*.json,
issue 8) after the predictor table; in the paper's order: the predictor table (from
compare/table.md: ADE/FDE and RMSE at 1-5 s per network, mean and spread over seeds, reductions beside the
paper's), the counterfactual table (counterfactual/summary.md, when the step ran), the per-step coverage
(coverage/*.md), the experiment's summary per variant and speed class (experiment/summary.md) and the figures
(PNG, each with its caption). summary.json carries the headline numbers under stable keys:
  scale, wall_s, git_revision, command,
  plan_input = {seeds, teacher/no_plan/constant_velocity: {ade_m, ade_std_m, fde_m, fde_std_m},
                fde_ratio_teacher_to_no_plan: {mean, std, per_seed}, fde_ratio_teacher_to_cv}, or null,
  predictors[network][size] = {ade_m, ade_std_m, fde_m, fde_std_m, models},
  reductions = [{size, student_vs, ade_percent, fde_percent, paper_simulator_ade_percent, ...}],
  coverage[report][predictor] = {per_step_min, per_step_max, whole_trajectory, mean_area_m2, samples},
  experiment[speed_class][variant] = {runs, ok, collision_rate, at_fault_collision_rate,
                                      safety_violation_rate, lane_change_completed_rate, min_distance_m_mean},
  counterfactual = counterfactual/summary.json, or null.
A missing or malformed input names the file and exits with status 2.
"""

import argparse
import csv
import json
import os
import subprocess
import sys


class InputError(Exception):
    pass


def read_json(path):
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except FileNotFoundError:
        raise InputError(f"{path}: missing (did its reproduce.sh step run?)")
    except json.JSONDecodeError as e:
        raise InputError(f"{path}: not valid JSON ({e})")


def read_text(path):
    try:
        with open(path, encoding="utf-8") as f:
            return f.read()
    except FileNotFoundError:
        raise InputError(f"{path}: missing (did its reproduce.sh step run?)")


def demote(markdown, levels=2):
    """Headings of an embedded Markdown file two levels down, so they nest under the report's sections."""
    out = []
    for line in markdown.splitlines():
        if line.startswith("#"):
            line = "#" * levels + line
        out.append(line)
    return "\n".join(out).strip() + "\n"


def predictor_summary(table, path):
    result = {}
    try:
        for row in table["summary"]:
            scores = row["scores"]
            ade, fde = scores.get("ade_m"), scores.get("fde_m")
            if not ade or not fde:
                continue
            size = row["size"] if row["size"] else "teacher_set"
            result.setdefault(row["network"], {})[size] = {
                "ade_m": ade["mean"], "ade_std_m": ade["std"], "fde_m": fde["mean"], "fde_std_m": fde["std"],
                "models": row["models"]}
        return result, table.get("reductions", [])
    except (KeyError, TypeError) as e:
        raise InputError(f"{path}: key {e} missing or malformed (expected the table.json of compare-predictors)")


def plan_input_summary(d):
    """Teacher vs no-plan ablation over training seeds (plan_input/seed*.json, `iaplan evaluate` output)."""
    folder = os.path.join(d, "plan_input")
    files = sorted(f for f in os.listdir(folder) if f.startswith("seed") and f.endswith(".json")) \
        if os.path.isdir(folder) else []
    if not files:
        return None, []
    per = {"teacher": [], "no_plan": [], "constant_velocity": []}
    seeds = []
    for name in files:
        path = os.path.join(folder, name)
        models = read_json(path).get("models")
        try:
            for k in per:
                per[k].append((models[k]["ade_m"], models[k]["fde_m"]))
        except (KeyError, TypeError) as e:
            raise InputError(f"{path}: key {e} missing (expected `iaplan evaluate` output with teacher and no_plan)")
        seeds.append(name[len("seed"):-len(".json")])

    def mean_std(xs):
        m = sum(xs) / len(xs)
        sd = (sum((x - m) ** 2 for x in xs) / (len(xs) - 1)) ** 0.5 if len(xs) > 1 else 0.0
        return m, sd

    summary = {"seeds": seeds}
    for k, rows in per.items():
        (a, a_sd), (f, f_sd) = mean_std([r[0] for r in rows]), mean_std([r[1] for r in rows])
        summary[k] = {"ade_m": a, "ade_std_m": a_sd, "fde_m": f, "fde_std_m": f_sd}
    ratios = [t[1] / n[1] for t, n in zip(per["teacher"], per["no_plan"])]
    r, r_sd = mean_std(ratios)
    summary["fde_ratio_teacher_to_no_plan"] = {"mean": r, "std": r_sd, "per_seed": ratios}
    cv_ratios = [t[1] / c[1] for t, c in zip(per["teacher"], per["constant_velocity"])]
    c, c_sd = mean_std(cv_ratios)
    summary["fde_ratio_teacher_to_cv"] = {"mean": c, "std": c_sd, "per_seed": cv_ratios}
    md = ["### The plan input: the teacher against its no-plan ablation over training seeds\n",
          f"Held-out HDV-HDV test split; the same recipe and data, training seeds {', '.join(seeds)} "
          "(`plan_input/seed*.json`). Mean ± standard deviation over the seeds. Issue 8's targets: teacher FDE "
          "≤ 0.80× the ablation's, and ≤ 0.5× constant velocity.\n",
          "| model | ADE [m] | FDE [m] |", "|---|---:|---:|"]
    for k in per:
        v = summary[k]
        md.append(f"| {k} | {v['ade_m']:.3f} ± {v['ade_std_m']:.3f} | {v['fde_m']:.3f} ± {v['fde_std_m']:.3f} |")
    md.append(f"\nFDE teacher / no-plan: **{r:.3f} ± {r_sd:.3f}** (per seed "
              + ", ".join(f"{x:.3f}" for x in ratios) + f"); teacher / constant velocity: {c:.3f} ± {c_sd:.3f}.\n")
    return summary, md


def coverage_summary(path):
    report = read_json(path)
    out = {}
    try:
        for name, r in report.items():
            inside = r["inside_fraction"]
            out[name] = {"per_step_min": min(inside), "per_step_max": max(inside),
                         "whole_trajectory": r["whole_trajectory"], "mean_area_m2": r["mean_area_m2"],
                         "samples": r["samples"]}
    except (KeyError, TypeError, ValueError) as e:
        raise InputError(f"{path}: key {e} missing or malformed (expected the JSON of iaplan coverage)")
    return out


def rate_summary(path, rates, mean_column, mean_key, missing):
    """summary[speed_class][variant] = {runs, ok, <rate>_rate for each of `rates` (share of ok runs with the
    column > 0.5), <mean_key> (mean of mean_column over ok runs, None without values)} of an experiment's
    metrics.csv; `missing` says which step should have written it."""
    groups = {}
    try:
        with open(path, newline="", encoding="utf-8") as f:
            for row in csv.DictReader(f):
                for cls in (row["speed_class"], "all"):
                    g = groups.setdefault(cls, {}).setdefault(row["variant"], {"runs": 0, "ok": 0, "values": []})
                    g["runs"] += 1
                    if row["status"] != "ok":
                        continue
                    g["ok"] += 1
                    for r in rates:
                        g[r] = g.get(r, 0) + int(row[r] not in ("", "nan") and float(row[r]) > 0.5)
                    if row[mean_column] not in ("", "nan"):
                        g["values"].append(float(row[mean_column]))
    except FileNotFoundError:
        raise InputError(f"{path}: missing ({missing})")
    except (KeyError, ValueError) as e:
        raise InputError(f"{path}: column {e} missing or not a number (expected iaplan experiment's metrics.csv)")
    out = {}
    for cls, variants in groups.items():
        for v, g in variants.items():
            n = max(g["ok"], 1)
            entry = {"runs": g["runs"], "ok": g["ok"]}
            for r in rates:
                entry[r + "_rate"] = g.get(r, 0) / n
            entry[mean_key] = sum(g["values"]) / len(g["values"]) if g["values"] else None
            out.setdefault(cls, {})[v] = entry
    return out


def experiment_summary(path):
    return rate_summary(path, ["crash", "collision", "road_departure", "at_fault_collision", "safety_violation",
                               "lane_change_completed"], "min_distance_m", "min_distance_m_mean",
                        "did the experiment step run?")


def figure(md, png, caption_file=None, caption=None, base=""):
    rel = os.path.relpath(png, base)
    if caption is None and caption_file and os.path.exists(caption_file):
        caption = read_text(caption_file).strip()
    md.append(f"![{os.path.basename(png)}]({rel})\n")
    if caption:
        md.append(f"*{caption}*\n")


def git_revision(root):
    try:
        return subprocess.run(["git", "-C", root, "describe", "--always", "--dirty"], capture_output=True,
                              text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def experiment_report(d, a, root):
    """The report of one `iaplan experiment` folder (scripts/main.sh): its summary and figures."""
    md = [f"# iaplan experiment report\n",
          f"`{a.command}` at revision `{git_revision(root)}`. Tables: `summary.md` (rates with Wilson intervals, "
          "means with bootstrap intervals, paired differences), one row per run in `metrics.csv`; how to read "
          "them: docs/experiments.md.\n"]
    md.append(demote(read_text(os.path.join(d, "summary.md")), 1))
    fig_dir = os.path.join(d, "figures")
    if os.path.isdir(fig_dir):
        md.append("## Figures\n")
        for name in sorted(os.listdir(fig_dir)):
            if name.endswith(".png"):
                path = os.path.join(fig_dir, name)
                figure(md, path, caption_file=os.path.splitext(path)[0] + ".txt", base=d)
    summary = {"command": a.command, "git_revision": git_revision(root),
               "experiment": experiment_summary(os.path.join(d, "metrics.csv"))}
    return md, summary


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("dir")
    p.add_argument("--scale", default="default")
    p.add_argument("--wall-s", type=float, default=None)
    p.add_argument("--command", default="scripts/reproduce.sh")
    a = p.parse_args()
    d = a.dir
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    manifest = os.path.join(d, "manifest.json")
    if os.path.exists(manifest) and read_json(manifest).get("format") == "iaplan-experiment":
        md, summary = experiment_report(d, a, root)
        write_outputs(d, md, summary)
        return
    md = [f"# iaplan reproduction report ({a.scale} scale)\n",
          f"Produced by `{a.command}` at revision `{git_revision(root)}`"
          + (f" in {a.wall_s / 60:.1f} min" if a.wall_s else "") + ". Every number below is read from the files "
          "of this folder; the commands of each step are in `scripts/reproduce.sh`.\n"]

    # 1. Predictors (paper Table II / Figs. 9, 11), then the plan input over seeds (issue 8).
    table_json = os.path.join(d, "compare", "table.json")
    predictors, reductions = predictor_summary(read_json(table_json), table_json)
    md.append("## 1. Predictors: teacher, student and baselines on closed-loop AV-HDV test data\n")
    md.append("Trained on this run's HDV-HDV (teacher) and closed-loop AV-HDV (students) data; scored on the "
              "AV-HDV test split. Mean and spread over the seeds; the reductions stand beside the paper's.\n")
    md.append(demote(read_text(os.path.join(d, "compare", "table.md"))))
    for name, caption in (("fig9_networks.png", "Fig. 9: ADE/FDE per network and student-data size."),
                          ("fig11_student_vs_ctf.png", "Fig. 11: hint + distillation against distillation alone.")):
        png = os.path.join(d, "compare", name)
        if os.path.exists(png):
            figure(md, png, caption=caption, base=d)
    plan_input, plan_md = plan_input_summary(d)
    md.extend(plan_md)

    # 2. Counterfactual.
    md.append("## 2. Counterfactual (what-if) evaluation against SUMO re-simulation\n")
    cf_md = os.path.join(d, "counterfactual", "summary.md")
    counterfactual = None
    if os.path.exists(cf_md):
        md.append(demote(read_text(cf_md)))
        counterfactual = read_json(os.path.join(d, "counterfactual", "summary.json"))
    else:
        md.append("Not run: this build has no `iaplan counterfactual` command.\n")

    # 3. Coverage.
    md.append("## 3. Coverage of the 95 % regions per horizon step\n")
    md.append("Fraction of true target positions inside the calibrated region at each step (target 0.95, "
              "band 0.93-0.97); the full reports with region areas are in `coverage/`.\n")
    coverage = {}
    columns = []
    for name, title in (("teacher_hdv_test", "teacher, HDV-HDV test"),
                        ("cv_hdv_test", "CV, HDV-HDV test"),
                        ("teacher_av_test", "teacher (HDV-HDV calibration), closed-loop test"),
                        ("teacher_recalibrated_av_test", "teacher (closed-loop calibration), closed-loop test"),
                        ("student_av_test", "student (closed-loop calibration), closed-loop test")):
        path = os.path.join(d, "coverage", name + ".md.json")
        coverage[name] = coverage_summary(path)
        report = read_json(path)
        for predictor, r in report.items():
            columns.append((title, r["inside_fraction"], r["whole_trajectory"], r["mean_area_m2"]))
    md.append("| step | horizon [s] | " + " | ".join(c[0] for c in columns) + " |")
    md.append("|---:|---:|" + "---:|" * len(columns))
    steps = len(columns[0][1]) if columns else 0
    for k in range(steps):
        md.append(f"| {k + 1} | {0.2 * (k + 1):.1f} | " + " | ".join(f"{c[1][k]:.3f}" for c in columns) + " |")
    md.append("| whole trajectory | | " + " | ".join(f"{c[2]:.3f}" for c in columns) + " |")
    md.append("| mean area [m²] | | " + " | ".join(f"{c[3]:.1f}" for c in columns) + " |\n")
    for png, caption in (("coverage_hdv_test.png", None), ("coverage_closed_loop.png", None)):
        path = os.path.join(d, "figures", png)
        figure(md, path, caption_file=os.path.splitext(path)[0] + ".txt", caption=caption, base=d)

    # 4. Experiment.
    md.append("## 4. Paired closed-loop experiment\n")
    md.append(demote(read_text(os.path.join(d, "experiment", "summary.md"))))
    experiment = experiment_summary(os.path.join(d, "experiment", "metrics.csv"))
    fig_dir = os.path.join(d, "figures", "experiment")
    if os.path.isdir(fig_dir):
        md.append("### Figures (Figs. 14-21 style episode panels, ellipses, minimum-distance distributions)\n")
        for name in sorted(os.listdir(fig_dir)):
            if name.endswith(".png"):
                path = os.path.join(fig_dir, name)
                figure(md, path, caption_file=os.path.splitext(path)[0] + ".txt", base=d)

    # 5. The forced merge (configs/merge.yaml), when the run has it.
    merge = merge_section(d, md)

    summary = {"scale": a.scale, "wall_s": a.wall_s, "git_revision": git_revision(root), "command": a.command,
               "plan_input": plan_input, "predictors": predictors, "reductions": reductions, "coverage": coverage,
               "experiment": experiment, "counterfactual": counterfactual, "merge": merge}
    write_outputs(d, md, summary)


def merge_summary(path):
    """merge[speed_class][variant] = {runs, ok, merge_success_rate, frozen_rate, crash_rate, ...,
    mean_speed_mps} of a merge experiment's metrics.csv."""
    return rate_summary(path, ["merge_success", "frozen", "crash", "collision", "road_departure", "safety_violation"],
                        "mean_speed_mps", "mean_speed_mps", "did the merge step run?")


def merge_section(d, md):
    """Section 5 of the report: the forced-merge experiment of DIR/merge (None when the run has none)."""
    metrics = os.path.join(d, "merge", "metrics.csv")
    if not os.path.exists(metrics):
        return None
    md.append("## 5. Forced merge (configs/merge.yaml)\n")
    md.append("The AV's lane ends 100-250 m ahead; the lane beside carries a platoon of HDVs at 1-3 s gaps, each "
              "yielding, contesting or indifferent. Variants that can read the HDVs' response (the student, the "
              "teacher, the fine-tuned teacher) against those that cannot (the no-plan ablation, constant "
              "velocity) and SUMO's own driver; definitions in docs/experiments.md.\n")
    merge = merge_summary(metrics)
    md.append("| variant | runs | merge success | frozen | crash | safety violation | mean speed [m/s] |")
    md.append("|---|---:|---:|---:|---:|---:|---:|")
    for v, e in merge["all"].items():
        speed = f"{e['mean_speed_mps']:.2f}" if e["mean_speed_mps"] is not None else "-"
        md.append(f"| {v} | {e['runs']} | {e['merge_success_rate']:.3f} | {e['frozen_rate']:.3f} | "
                  f"{e['crash_rate']:.3f} | {e['safety_violation_rate']:.3f} | {speed} |")
    md.append("\nThe experiment's own summary (intervals and paired differences) is `merge/summary.md`.\n")
    for png, caption in (("merge_success_vs_density.png", "Merge success per variant against the target lane's "
                          "density at the start (quartile bins, Wilson 95 % intervals)."),
                         ("merge_episode.png", "One encounter where the interaction-aware AV merges and the "
                          "constant-velocity planner does not.")):
        path = os.path.join(d, "figures", "merge", png)
        if os.path.exists(path):
            figure(md, path, caption=caption, base=d)
    return merge


def write_outputs(d, md, summary):
    for name, text in (("report.md", "\n".join(md)), ("summary.json", json.dumps(summary, indent=1) + "\n")):
        tmp = os.path.join(d, name + ".tmp")
        with open(tmp, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, os.path.join(d, name))
    print(f"report: wrote {os.path.join(d, 'report.md')} and summary.json")


if __name__ == "__main__":
    try:
        main()
    except InputError as e:
        print(f"make_report.py: error: {e}", file=sys.stderr)
        sys.exit(2)
