#include "experiment/counterfactual_report.hpp"

#include <cmath>
#include <cstdio>
#include <set>

namespace iaplan::experiment {
namespace {

using nlohmann::json;

// Below this share of scenes where some candidate changes the target's response, the summary warns that the
// plan-sensitivity figures rest on few scenes (the default config's pipeline-driven scenes: 6 %, scripted 31 %).
constexpr double kFewAnsweringScenes = 0.15;

std::string fmt(double v, const char* format = "%.3f") { return format_number(v, format); }

std::string spread_cell(const json& spread) {
  if (spread.at("n").get<int>() == 0) {
    return "–";
  }
  auto num = [](const json& v) { return v.is_number() ? fmt(v.get<double>()) : std::string("–"); };
  const json& ci = spread.at("scene_bootstrap_ci95");
  return num(spread.at("mean")) + " ± " + num(spread.at("std")) + " [" + num(ci.at(0)) + ", " + num(ci.at(1)) + "]";
}

std::string number_cell(const json& v) { return v.is_number() ? fmt(v.get<double>()) : std::string("–"); }

// In how many scenes some candidate changed the target's response (the responsive branches' scenes, the same for
// every model: the threshold is on the true paths), and a warning when few did: the plan sensitivity then rests on
// those scenes, and with the pipeline policy the scenes depend on the config's own models (docs/experiments.md).
std::string answering_scenes_note(const json& s, const AppConfig& config) {
  const int scenes = s["scenes"]["ok"].get<int>();
  if (scenes == 0 || !s["models"].contains("cv")) {
    return "";
  }
  const int answering = s["models"]["cv"]["responsive"]["ade_m"]["scenes"].get<int>();
  const double share = static_cast<double>(answering) / scenes;
  char line[512];
  std::snprintf(line, sizeof line,
                "The target answers the plan (some candidate moves its path by more than %.1f m on average from its "
                "path under the driven motion) in %d of %d scenes (%.0f %%).",
                s["responsive_threshold_m"].get<double>(), answering, scenes, 100.0 * share);
  std::string md = line;
  if (share < kFewAnsweringScenes) {
    md += " **Few scenes answer the plan:** the sensitivity r and slope rest on those.";
    if (config.policy == "pipeline") {
      md +=
          " Before the branch the AV is driven by the config's own predictor and planner, so the scenes change "
          "with its models; `--policy scripted` gives scenes that do not (docs/experiments.md).";
    }
  }
  return md + "\n\n";
}

// Header, the ADE/FDE and sensitivity table, and why a sensitivity is undefined.
std::string markdown_overview(const json& s, const std::vector<std::string>& models, const AppConfig& config,
                              const CounterfactualOptions& options) {
  std::string md = "# Counterfactual evaluation\n\n";
  char head[512];
  std::snprintf(head, sizeof head,
                "%d scenes requested, %d scored, %d failed; %d branches scored, %d failed. Config %s (hash %s), seed "
                "%llu. Branching instant: the AV's lane-change request + %.2f s; before it the AV is driven by the "
                "`%s` policy.\n\n",
                s["scenes"]["requested"].get<int>(), s["scenes"]["ok"].get<int>(), s["scenes"]["failed"].get<int>(),
                s["branches"]["ok"].get<int>(), s["branches"]["failed"].get<int>(), config.source.c_str(),
                config.config_hash.c_str(), config.sim.seed, options.branch_delay_s, config.policy.c_str());
  md += head;
  md += answering_scenes_note(s, config);
  md +=
      "Errors of the target's predicted 5 s response against SUMO's re-simulation [m]: mean ± standard deviation "
      "over branches [bootstrap 95 % interval of the mean over scenes]. *Candidates*: every planner candidate at "
      "the branching instant; *driven*: the motion the policy actually drove (the future a data set holds). "
      "Plan sensitivity: Pearson r between the predicted and the true mean distance of the target's responses to "
      "two candidates, over all candidate pairs of all scenes; *slope*: the least-squares slope of the predicted "
      "on the true difference; *calibration slope*: of the true on the predicted. Their product is r², so a model "
      "that predicts the mean true effect of each pair (calibration slope 1) has slope r²: a slope below 1 can be "
      "what the scenes leave unpredictable rather than a plan effect predicted too small.\n\n";
  md +=
      "| model | ADE candidates | FDE candidates | ADE driven | FDE driven | sensitivity r (pairs) | slope | "
      "calibration slope | mean predicted / true difference |\n|---|---|---|---|---|---|---|---|---|\n";
  for (const std::string& m : models) {
    const json& mj = s["models"][m];
    const json& sens = mj["sensitivity"];
    const std::string r = sens["pearson_r"].is_number() ? fmt(sens["pearson_r"].get<double>()) : "undefined";
    md += "| " + m + " | " + spread_cell(mj["candidates"]["ade_m"]) + " | " + spread_cell(mj["candidates"]["fde_m"]) +
          " | " + spread_cell(mj["driven"]["ade_m"]) + " | " + spread_cell(mj["driven"]["fde_m"]) + " | " + r + " (" +
          std::to_string(sens["pairs"].get<int>()) + ") | " + number_cell(sens["slope"]) + " | " +
          number_cell(sens["calibration_slope"]) + " | " + number_cell(sens["mean_predicted_difference_m"]) + " / " +
          number_cell(sens["mean_true_difference_m"]) + " |\n";
  }
  md += "\n";
  for (const std::string& m : models) {
    const json& sens = s["models"][m]["sensitivity"];
    if (!sens["undefined_reason"].is_null()) {
      md += "- `" + m + "`: sensitivity undefined: " + sens["undefined_reason"].get<std::string>() + ".\n";
    }
  }
  return md;
}

// Plan sensitivity by the kinds of the two plans: r (pairs), mean predicted / true difference.
std::string markdown_sensitivity_by_kind(const json& s, const std::vector<std::string>& models) {
  std::set<std::string> classes;
  for (const std::string& m : models) {
    for (const auto& [name, v] : s["models"][m]["sensitivity"]["by_pair_kind"].items()) {
      classes.insert(name);
    }
  }
  std::string md =
      "\n## Plan sensitivity by the kinds of the two plans\n\nPearson r (pairs); mean predicted / true "
      "difference of the target's responses [m].\n\n| model |";
  std::string rule = "|---|";
  for (const auto& c : classes) {
    md += " " + c + " |";
    rule += "---|";
  }
  md += "\n" + rule + "\n";
  for (const std::string& m : models) {
    md += "| " + m + " |";
    const json& by = s["models"][m]["sensitivity"]["by_pair_kind"];
    for (const auto& c : classes) {
      if (!by.contains(c)) {
        md += " – |";
        continue;
      }
      const json& e = by[c];
      md += " " + (e["pearson_r"].is_number() ? fmt(e["pearson_r"].get<double>()) : std::string("undefined")) + " (" +
            std::to_string(e["pairs"].get<int>()) + "); " + number_cell(e["mean_predicted_difference_m"]) + " / " +
            number_cell(e["mean_true_difference_m"]) + " |";
    }
    md += "\n";
  }
  return md;
}

// The responsive branches and the paired ADE differences between every two models.
std::string markdown_comparisons(const json& s, const std::vector<std::string>& models) {
  std::string md =
      markdown_sensitivity_by_kind(s, models) +
      "\n## Candidate branches where the plan changed the target's response\n\nThe target's true path differs "
      "from its path under the driven motion by more than " +
      fmt(s["responsive_threshold_m"].get<double>(), "%.1f") +
      " m on average [m]:\n\n| model | ADE | FDE | branches |\n|---|---|---|---|\n";
  for (const std::string& m : models) {
    const json& r = s["models"][m]["responsive"];
    md += "| " + m + " | " + spread_cell(r["ade_m"]) + " | " + spread_cell(r["fde_m"]) + " | " +
          std::to_string(r["ade_m"]["n"].get<int>()) + " |\n";
  }
  md +=
      "\n## Paired ADE differences on the candidate branches (row − column) [m]\n\nMean over branches ± "
      "standard deviation [bootstrap 95 % interval over scenes]; negative: the row's model is closer to SUMO.\n\n"
      "| model |";
  std::string rule = "|---|";
  for (const std::string& m : models) {
    md += " " + m + " |";
    rule += "---|";
  }
  md += "\n" + rule + "\n";
  for (const std::string& m : models) {
    md += "| " + m + " |";
    for (const std::string& other : models) {
      const json& paired = s["models"][m]["paired_ade_difference_m"];
      md += " " + (paired.contains(other) ? spread_cell(paired[other]) : std::string("–")) + " |";
    }
    md += "\n";
  }
  return md;
}

// ADE by plan kind and the worst plans.
std::string markdown_plans(const json& s, const std::vector<std::string>& models) {
  std::string md = "\n## ADE by plan kind [m]\n\n| model |";
  std::set<std::string> kinds;
  for (const std::string& m : models) {
    for (const auto& [kind, v] : s["models"][m]["by_kind"].items()) {
      kinds.insert(kind);
    }
  }
  std::string rule = "|---|";
  for (const auto& k : kinds) {
    md += " " + k + " |";
    rule += "---|";
  }
  md += "\n" + rule + "\n";
  for (const std::string& m : models) {
    md += "| " + m + " |";
    const json& by = s["models"][m]["by_kind"];
    for (const auto& k : kinds) {
      md +=
          " " +
          (by.contains(k) ? spread_cell(by[k]["ade_m"]) + " (n " + std::to_string(by[k]["ade_m"]["n"].get<int>()) + ")"
                          : std::string("–")) +
          " |";
    }
    md += "\n";
  }
  md += "\n## Worst plans (highest mean ADE) [m]\n\n| model | worst plans (ADE, FDE) |\n|---|---|\n";
  for (const std::string& m : models) {
    std::string list;
    for (const json& p : s["models"][m]["worst_plans"]) {
      const json& entry = s["models"][m]["by_plan"][p.get<std::string>()];
      list += (list.empty() ? "" : "; ") + p.get<std::string>() + " (" + fmt(entry["ade_m"]["mean"].get<double>()) +
              ", " + fmt(entry["fde_m"]["mean"].get<double>()) + ")";
    }
    md += "| " + m + " | " + list + " |\n";
  }
  return md;
}

}  // namespace

std::string counterfactual_markdown(const json& s, const std::vector<std::string>& models, const AppConfig& config,
                                    const CounterfactualOptions& options, const std::vector<std::string>& failures) {
  std::string md =
      markdown_overview(s, models, config, options) + markdown_comparisons(s, models) + markdown_plans(s, models);
  if (!failures.empty()) {
    md += "\n## Failures\n\n";
    for (const auto& f : failures) {
      md += "- " + f + "\n";
    }
  }
  return md;
}

std::string format_number(double v, const char* format) {
  if (!std::isfinite(v)) {
    return "–";
  }
  char text[64];
  std::snprintf(text, sizeof text, format, v);
  return text;
}

}  // namespace iaplan::experiment
