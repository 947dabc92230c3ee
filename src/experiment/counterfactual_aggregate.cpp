// The tables of `iaplan counterfactual` from its part files (one JSON object per scene, written by the
// workers): spreads over branches with bootstrap intervals over scenes, plan sensitivity (Pearson r and slope
// over pairs of candidates), summary.json and branches.csv.
#include "experiment/counterfactual_aggregate.hpp"

#include "experiment/counterfactual_report.hpp"
#include "iaplan/common/statistics.hpp"
#include "iaplan/predict/compare.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace iaplan::experiment {
namespace {

using nlohmann::json;

constexpr int kWorstPlans = 3;
// A candidate branch is "responsive" when the target's true path differs from its path under the driven motion
// by more than this on average [m]: the plan changed what the target did.
constexpr double kResponsive_m = 0.5;

struct Spread {
  int n = 0;
  double mean = std::nan("");
  double std = std::nan("");
  Estimate scene_ci;  // bootstrap over scenes of the per-scene means
};

struct Pearson {
  int n = 0;
  double r = std::nan("");
  std::string undefined_reason;
  double mean_true = std::nan("");
  double mean_predicted = std::nan("");
  double max_predicted = 0.0;
  double slope = std::nan("");  // least-squares slope of the predicted on the true difference
  // ... and of the true on the predicted (slope · calibration_slope = r²): 1 when the true effect is on average
  // as large as predicted, whatever share of it the model can predict
  double calibration_slope = std::nan("");
};

Pearson pearson(const std::vector<std::pair<double, double>>& xy) {
  Pearson p;
  p.n = static_cast<int>(xy.size());
  if (p.n < 2) {
    p.undefined_reason = "fewer than two pairs";
    return p;
  }
  double mx = 0.0;
  double my = 0.0;
  for (const auto& [x, y] : xy) {
    mx += x;
    my += y;
    p.max_predicted = std::max(p.max_predicted, std::abs(y));
  }
  mx /= p.n;
  my /= p.n;
  p.mean_true = mx;
  p.mean_predicted = my;
  double sxx = 0.0;
  double syy = 0.0;
  double sxy = 0.0;
  for (const auto& [x, y] : xy) {
    sxx += (x - mx) * (x - mx);
    syy += (y - my) * (y - my);
    sxy += (x - mx) * (y - my);
  }
  if (p.max_predicted == 0.0) {
    p.undefined_reason = "the predicted difference is exactly 0 for every pair (the prediction ignores the plan)";
  } else if (p.max_predicted < predict::kNoPlanSensitivity_m) {
    char why[160];
    std::snprintf(why, sizeof why,
                  "the predicted differences are float rounding (at most %.1e m for any pair): the prediction does "
                  "not depend on the plan",
                  p.max_predicted);
    p.undefined_reason = why;
  } else if (!(syy > 0.0)) {
    p.undefined_reason = "the predicted difference is the same for every pair";
  } else if (!(sxx > 0.0)) {
    p.undefined_reason = "the true difference is the same for every pair";
  } else {
    p.r = sxy / std::sqrt(sxx * syy);
    p.slope = sxy / sxx;
    p.calibration_slope = sxy / syy;
  }
  return p;
}

// Values grouped by scene → spread over all values and a bootstrap interval over the scene means.
Spread spread(const std::map<int, std::vector<double>>& by_scene, const AppConfig& config, std::uint64_t salt) {
  Spread s;
  std::vector<double> all;
  std::vector<double> scene_means;
  for (const auto& [scene, values] : by_scene) {
    if (values.empty()) {
      continue;
    }
    double sum = 0.0;
    for (double v : values) {
      all.push_back(v);
      sum += v;
    }
    scene_means.push_back(sum / static_cast<double>(values.size()));
  }
  s.n = static_cast<int>(all.size());
  if (s.n == 0) {
    return s;
  }
  double sum = 0.0;
  for (double v : all) sum += v;
  s.mean = sum / s.n;
  double sq = 0.0;
  for (double v : all) sq += (v - s.mean) * (v - s.mean);
  s.std = s.n > 1 ? std::sqrt(sq / (s.n - 1)) : 0.0;
  s.scene_ci =
      bootstrap_mean(scene_means, config.experiment.bootstrap_resamples, config.experiment.bootstrap_seed + salt);
  return s;
}

json number_or_null(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json spread_json(const Spread& s) {
  return {{"n", s.n},
          {"mean", number_or_null(s.mean)},
          {"std", number_or_null(s.std)},
          {"scene_bootstrap_ci95", {number_or_null(s.scene_ci.low), number_or_null(s.scene_ci.high)}},
          {"scenes", s.scene_ci.n}};
}

std::string fmt(double v, const char* format = "%.3f") { return format_number(v, format); }

struct ModelTables {
  std::map<int, std::vector<double>> ade, fde;                          // candidate branches, by scene
  std::map<int, std::vector<double>> driven_ade, driven_fde;            // the driven motion, by scene
  std::map<int, std::vector<double>> responsive_ade, responsive_fde;    // candidates that changed the response
  std::map<std::string, std::map<int, std::vector<double>>> ade_minus;  // candidate branches, minus another model's
  std::map<std::string, std::map<int, std::vector<double>>> ade_by_kind, fde_by_kind;
  std::map<std::string, std::map<int, std::vector<double>>> ade_by_plan, fde_by_plan;
  std::vector<std::pair<double, double>> pairs;                                  // (true, predicted) difference
  std::map<std::string, std::vector<std::pair<double, double>>> pairs_by_class;  // by pair_class()
};

struct Aggregate {
  std::vector<std::string> models;
  std::map<std::string, ModelTables> tables;
  int scenes_ok = 0;
  int scenes_failed = 0;
  int branches_ok = 0;
  int branches_failed = 0;
  std::vector<std::string> failures;  // "scene k: reason"
};

Aggregate aggregate(const std::vector<json>& parts, const std::vector<std::string>& models) {
  Aggregate a;
  a.models = models;
  for (const json& scene : parts) {
    const int k = scene.at("scene").get<int>();
    if (!scene.at("ok").get<bool>()) {
      ++a.scenes_failed;
      a.failures.push_back("scene " + std::to_string(k) + ": " + scene.at("reason").get<std::string>());
      continue;
    }
    ++a.scenes_ok;
    for (const json& b : scene.at("branches")) {
      if (!b.at("ok").get<bool>()) {
        ++a.branches_failed;
        a.failures.push_back("scene " + std::to_string(k) + " plan " + std::to_string(b.at("plan").get<int>()) + ": " +
                             b.at("reason").get<std::string>());
        continue;
      }
      ++a.branches_ok;
      const std::string kind = b.at("kind").get<std::string>();
      const std::string description = b.at("description").get<std::string>();
      for (const std::string& m : models) {
        if (!b.contains("models") || !b["models"].contains(m)) {
          continue;
        }
        const double ade = b["models"][m].at("ade_m").get<double>();
        const double fde = b["models"][m].at("fde_m").get<double>();
        ModelTables& t = a.tables[m];
        if (kind == "driven") {
          t.driven_ade[k].push_back(ade);
          t.driven_fde[k].push_back(fde);
          continue;
        }
        t.ade[k].push_back(ade);
        t.fde[k].push_back(fde);
        if (b.at("true").at("difference_to_driven_m").get<double>() > kResponsive_m) {
          t.responsive_ade[k].push_back(ade);
          t.responsive_fde[k].push_back(fde);
        }
        t.ade_by_kind[kind][k].push_back(ade);
        t.fde_by_kind[kind][k].push_back(fde);
        t.ade_by_plan[description][k].push_back(ade);
        t.fde_by_plan[description][k].push_back(fde);
        for (const std::string& other : models) {
          if (other != m && b["models"].contains(other)) {
            t.ade_minus[other][k].push_back(ade - b["models"][other].at("ade_m").get<double>());
          }
        }
      }
    }
    for (const std::string& m : models) {
      if (scene.at("pairs").contains(m)) {
        for (const json& p : scene["pairs"][m]) {
          a.tables[m].pairs.emplace_back(p.at(0).get<double>(), p.at(1).get<double>());
          a.tables[m].pairs_by_class[p.at(2).get<std::string>()].emplace_back(p.at(0).get<double>(),
                                                                              p.at(1).get<double>());
        }
      }
    }
  }
  return a;
}

// Plans by mean ADE, worst first.
std::vector<std::pair<std::string, Spread>> ranked(const std::map<std::string, std::map<int, std::vector<double>>>& by,
                                                   const AppConfig& config) {
  std::vector<std::pair<std::string, Spread>> out;
  std::uint64_t salt = 100;
  for (const auto& [name, values] : by) {
    out.emplace_back(name, spread(values, config, salt++));
  }
  std::stable_sort(out.begin(), out.end(), [](const auto& x, const auto& y) { return x.second.mean > y.second.mean; });
  return out;
}

json pearson_json(const Pearson& p) {
  return {{"pairs", p.n},
          {"pearson_r", number_or_null(p.r)},
          {"undefined_reason", p.undefined_reason.empty() ? json(nullptr) : json(p.undefined_reason)},
          {"mean_true_difference_m", number_or_null(p.mean_true)},
          {"mean_predicted_difference_m", number_or_null(p.mean_predicted)},
          {"slope", number_or_null(p.slope)},
          {"calibration_slope", number_or_null(p.calibration_slope)},
          {"max_predicted_difference_m", p.max_predicted}};
}

json summary_json(const Aggregate& a, const AppConfig& config, int requested) {
  json j;
  j["format"] = "iaplan-counterfactual-summary";
  j["version"] = 1;
  j["scenes"] = {{"requested", requested}, {"ok", a.scenes_ok}, {"failed", a.scenes_failed}};
  j["branches"] = {{"ok", a.branches_ok}, {"failed", a.branches_failed}};
  j["responsive_threshold_m"] = kResponsive_m;
  j["models"] = json::object();
  std::uint64_t salt = 0;
  for (const std::string& m : a.models) {
    const auto it = a.tables.find(m);
    const ModelTables t = it != a.tables.end() ? it->second : ModelTables{};
    json mj;
    mj["candidates"] = {{"ade_m", spread_json(spread(t.ade, config, salt + 1))},
                        {"fde_m", spread_json(spread(t.fde, config, salt + 2))}};
    mj["driven"] = {{"ade_m", spread_json(spread(t.driven_ade, config, salt + 3))},
                    {"fde_m", spread_json(spread(t.driven_fde, config, salt + 4))}};
    mj["responsive"] = {{"ade_m", spread_json(spread(t.responsive_ade, config, salt + 8))},
                        {"fde_m", spread_json(spread(t.responsive_fde, config, salt + 9))}};
    json paired = json::object();
    for (const auto& [other, values] : t.ade_minus) {
      paired[other] = spread_json(spread(values, config, salt + 5));
    }
    mj["paired_ade_difference_m"] = paired;
    mj["sensitivity"] = pearson_json(pearson(t.pairs));
    json by_class = json::object();
    for (const auto& [name, xy] : t.pairs_by_class) {
      by_class[name] = pearson_json(pearson(xy));
    }
    mj["sensitivity"]["by_pair_kind"] = by_class;
    json kinds = json::object();
    for (const auto& [kind, s] : ranked(t.ade_by_kind, config)) {
      kinds[kind] = {{"ade_m", spread_json(s)},
                     {"fde_m", spread_json(spread(t.fde_by_kind.at(kind), config, salt + 6))}};
    }
    mj["by_kind"] = kinds;
    json plans = json::object();
    json worst = json::array();
    for (const auto& [plan, s] : ranked(t.ade_by_plan, config)) {
      plans[plan] = {{"ade_m", spread_json(s)},
                     {"fde_m", spread_json(spread(t.fde_by_plan.at(plan), config, salt + 7))}};
      if (static_cast<int>(worst.size()) < kWorstPlans) {
        worst.push_back(plan);
      }
    }
    mj["by_plan"] = plans;
    mj["worst_plans"] = worst;
    j["models"][m] = mj;
    salt += 10;
  }
  return j;
}

// "mean ± std [low, high]" of a spread_json() entry.
std::string branches_csv(const std::vector<json>& parts, const std::vector<std::string>& models) {
  std::string csv =
      "scene,kind,target_response,t_branch_s,plan,plan_kind,plan_description,model,status,ade_m,fde_m,true_ds_m,"
      "true_dd_m,true_mean_speed_mps,true_min_speed_mps,true_max_decel_mps2,true_lane_change,true_min_distance_m,"
      "collision,av_tracking_rms_m,true_difference_to_driven_m\n";
  for (const json& scene : parts) {
    if (!scene.at("ok").get<bool>()) {
      continue;
    }
    for (const json& b : scene.at("branches")) {
      for (const std::string& m : models) {
        csv += std::to_string(scene["scene"].get<int>()) + "," + scene["kind"].get<std::string>() + "," +
               scene["target_response"].get<std::string>() + "," + fmt(scene["t_branch_s"].get<double>(), "%.2f") +
               "," + std::to_string(b["plan"].get<int>()) + "," + b["kind"].get<std::string>() + "," +
               b["description"].get<std::string>() + "," + m + ",";
        const bool scored = b["ok"].get<bool>() && b.contains("models") && b["models"].contains(m);
        csv += scored ? "ok" : (b["ok"].get<bool>() ? "prediction_failed" : "branch_failed");
        if (scored) {
          const json& t = b["true"];
          csv += "," + fmt(b["models"][m]["ade_m"].get<double>(), "%.4f") + "," +
                 fmt(b["models"][m]["fde_m"].get<double>(), "%.4f") + "," + fmt(t["ds_m"].get<double>(), "%.4f") + "," +
                 fmt(t["dd_m"].get<double>(), "%.4f") + "," + fmt(t["mean_speed_mps"].get<double>(), "%.4f") + "," +
                 fmt(t["min_speed_mps"].get<double>(), "%.4f") + "," + fmt(t["max_decel_mps2"].get<double>(), "%.4f") +
                 "," + (t["lane_change"].get<bool>() ? "1" : "0") + "," +
                 fmt(t["min_distance_m"].get<double>(), "%.4f") + "," + (t["collision"].get<bool>() ? "1" : "0") + "," +
                 fmt(t["av_tracking_rms_m"].get<double>(), "%.4f") + "," +
                 fmt(t["difference_to_driven_m"].get<double>(), "%.4f");
        } else {
          csv += ",,,,,,,,,,,,";
        }
        csv += "\n";
      }
    }
  }
  return csv;
}

}  // namespace

CounterfactualTables counterfactual_tables(const std::vector<json>& parts, const std::vector<std::string>& models,
                                           const AppConfig& config, int requested) {
  const Aggregate a = aggregate(parts, models);
  CounterfactualTables t;
  t.summary = summary_json(a, config, requested);
  t.branches_csv = branches_csv(parts, models);
  t.scenes_ok = a.scenes_ok;
  t.scenes_failed = a.scenes_failed;
  t.failures = a.failures;
  return t;
}

}  // namespace iaplan::experiment
