#include "iaplan/predict/compare.hpp"

#include "iaplan/common/error.hpp"
#include "iaplan/predict/evaluation.hpp"
#include "iaplan/predict/metrics.hpp"
#include "iaplan/predict/transformer_predictor.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numeric>
#include <random>
#include <set>
#include <sstream>

namespace iaplan::predict {

using nlohmann::json;

std::vector<std::string> parse_student_sizes(const std::string& list, const std::string& option) {
  std::vector<std::string> out;
  std::stringstream in(list);
  std::string item;
  while (std::getline(in, item, ',')) {
    item.erase(0, item.find_first_not_of(" \t"));
    item.erase(item.find_last_not_of(" \t") + 1);
    if (item != "all") {
      char* end = nullptr;
      const double v = std::strtod(item.c_str(), &end);
      if (item.empty() || end != item.c_str() + item.size() || !std::isfinite(v) || v <= 0.0) {
        throw InputError(option + " '" + list + "': entry '" + item +
                         "' is neither a fraction > 0 of the teacher set's samples nor 'all'");
      }
    }
    if (std::find(out.begin(), out.end(), item) != out.end()) {
      throw InputError(option + " '" + list + "': '" + item + "' is given twice");
    }
    out.push_back(item);
  }
  if (out.empty()) throw InputError(option + ": no sizes given");
  return out;
}

Dataset subsample_episodes(const Dataset& student, std::uint64_t seed, StudentSize& size) {
  const int n = static_cast<int>(student.episodes.size());
  std::vector<int> order(static_cast<std::size_t>(n));
  std::iota(order.begin(), order.end(), 0);
  std::mt19937_64 rng(seed);
  for (int i = n - 1; i > 0; --i) {
    std::swap(order[i], order[static_cast<int>(rng() % static_cast<std::uint64_t>(i + 1))]);
  }
  size.capped = size.requested_samples > student.samples();
  std::vector<int> chosen;
  std::int64_t samples = 0;
  for (int index : order) {
    if (samples >= size.requested_samples && chosen.size() >= 2) break;
    chosen.push_back(index);
    samples += student.episodes[static_cast<std::size_t>(index)].samples;
  }
  std::sort(chosen.begin(), chosen.end());
  Dataset out = select_episodes(student, chosen);
  size.samples = out.samples();
  size.episodes = static_cast<int>(out.episodes.size());
  return out;
}

namespace {

std::string second_key(const char* what, int second) {
  return std::string(what) + "_" + std::to_string(second) + "s_m";
}

std::map<std::string, double> metric_columns(const TrajectoryMetrics& m) {
  std::map<std::string, double> out{{"ade_m", m.ade_m}, {"fde_m", m.fde_m}};
  for (int s = 0; s < kMetricSeconds; ++s) {
    out[second_key("ade", s + 1)] = m.ade_at_s[s];
    out[second_key("fde", s + 1)] = m.fde_at_s[s];
    out[second_key("rmse", s + 1)] = m.rmse_at_s[s];
  }
  return out;
}

}  // namespace

std::vector<std::string> TestSetScorer::columns() const {
  std::vector<std::string> out{"ade_m", "fde_m"};
  for (const char* what : {"ade", "fde", "rmse"}) {
    for (int s = 1; s <= kMetricSeconds; ++s) out.push_back(second_key(what, s));
  }
  return out;
}

std::map<std::string, double> TestSetScorer::score(const ComparedModel& model) const {
  if (model.network == "cv" || model.network == "ca") {
    const EvaluationTable baselines = evaluate_baselines(test_);
    return metric_columns(baselines.rows[model.network == "cv" ? 0 : 1].second);
  }
  return metric_columns(evaluate_model(test_, model.file, 1));
}

namespace {

double mean_distance(const PredictedPath& a, const PredictedPath& b) {
  double sum = 0.0;
  for (std::size_t t = 0; t < a.size(); ++t) sum += std::hypot(a[t].s_m - b[t].s_m, a[t].d_m - b[t].d_m);
  return sum / static_cast<double>(a.size());
}

/// Every record's predicted target path for `model` (cv, ca or a model file), in record order.
std::vector<PredictedPath> predictions_of(const Dataset& data, const ComparedModel& model) {
  std::vector<PredictedPath> out;
  out.reserve(static_cast<std::size_t>(data.samples()));
  if (model.network == "cv" || model.network == "ca") {
    for (std::int64_t i = 0; i < data.samples(); ++i) {
      const PredictionScene scene = scene_of(data, i);
      out.push_back(model.network == "cv" ? constant_velocity_prediction(scene)
                                          : constant_acceleration_prediction(scene));
    }
    return out;
  }
  const auto predictor = TransformerPredictor::load(model.file, nullptr, 1);
  constexpr std::int64_t kBatch = 256;
  for (std::int64_t first = 0; first < data.samples(); first += kBatch) {
    const auto count = std::min(kBatch, data.samples() - first);
    const PredictionResult r = predictor->predict_records(data, first, count);
    if (!r.ok()) {
      throw std::runtime_error("model '" + model.file.string() + "' failed on counterfactual branches " +
                               std::to_string(first) + ".." + std::to_string(first + count - 1) + ": " +
                               to_string(r.status) + ": " + r.message);
    }
    out.insert(out.end(), r.hdv.begin(), r.hdv.end());
  }
  return out;
}

}  // namespace

CounterfactualScorer::CounterfactualScorer(const Dataset& branches) : branches_(branches) {
  std::int64_t candidates = 0;
  for (const auto& e : branches_.episodes) candidates += std::max<std::int64_t>(0, e.samples - 1);
  if (candidates == 0) {
    throw InputError("counterfactual branches '" + branches_.source +
                     "': no scene has a candidate branch besides the driven motion (expected the branches/ data "
                     "set of an `iaplan counterfactual` run)");
  }
}

std::vector<std::string> CounterfactualScorer::columns() const {
  return {"cf_ade_m", "cf_fde_m", "cf_sensitivity_r", "cf_sensitivity_slope"};
}

std::map<std::string, double> CounterfactualScorer::score(const ComparedModel& model) const {
  const std::vector<PredictedPath> predicted = predictions_of(branches_, model);
  double ade = 0.0, fde = 0.0, max_predicted = 0.0;
  int branches = 0;
  std::vector<std::pair<double, double>> pairs;  // (true, predicted) differences
  std::vector<PredictedPath> truth;
  for (const auto& e : branches_.episodes) {
    truth.clear();
    for (std::int64_t i = e.first_sample; i < e.first_sample + e.samples; ++i)
      truth.push_back(target_future_of(branches_, i));
    for (std::int64_t a = 1; a < e.samples; ++a) {  // record 0 of a scene is the driven motion
      const PredictedPath& p = predicted[static_cast<std::size_t>(e.first_sample + a)];
      const PredictedPath& t = truth[static_cast<std::size_t>(a)];
      ade += mean_distance(p, t);
      fde += std::hypot(p.back().s_m - t.back().s_m, p.back().d_m - t.back().d_m);
      ++branches;
      for (std::int64_t b = a + 1; b < e.samples; ++b) {
        const double d_pred = mean_distance(p, predicted[static_cast<std::size_t>(e.first_sample + b)]);
        pairs.emplace_back(mean_distance(t, truth[static_cast<std::size_t>(b)]), d_pred);
        max_predicted = std::max(max_predicted, d_pred);
      }
    }
  }
  std::map<std::string, double> out{{"cf_ade_m", ade / branches}, {"cf_fde_m", fde / branches}};
  if (max_predicted < kNoPlanSensitivity_m || pairs.size() < 3) return out;
  double mt = 0.0, mp = 0.0;
  for (const auto& [t, p] : pairs) {
    mt += t;
    mp += p;
  }
  mt /= static_cast<double>(pairs.size());
  mp /= static_cast<double>(pairs.size());
  double stt = 0.0, spp = 0.0, stp = 0.0;
  for (const auto& [t, p] : pairs) {
    stt += (t - mt) * (t - mt);
    spp += (p - mp) * (p - mp);
    stp += (t - mt) * (p - mp);
  }
  if (stt > 0.0 && spp > 0.0) {
    out["cf_sensitivity_r"] = stp / std::sqrt(stt * spp);
    out["cf_sensitivity_slope"] = stp / stt;
  }
  return out;
}

std::vector<ModelScores> score_models(const std::vector<ComparedModel>& models,
                                      const std::vector<const ModelScorer*>& scorers) {
  std::vector<ModelScores> out;
  for (const auto& m : models) {
    ModelScores s{m, {}};
    for (const ModelScorer* scorer : scorers) {
      for (const auto& [key, value] : scorer->score(m)) s.scores[key] = value;
    }
    out.push_back(std::move(s));
  }
  return out;
}

Spread spread_of(const CompareTable& table, const std::string& network, const std::string& size,
                 const std::string& column) {
  std::vector<double> values;
  for (const auto& m : table.models) {
    if (m.model.network != network || (!m.model.size.empty() && m.model.size != size)) continue;
    const auto it = m.scores.find(column);
    if (it != m.scores.end()) values.push_back(it->second);
  }
  Spread s;
  s.count = static_cast<int>(values.size());
  if (values.empty()) return s;
  s.mean = std::accumulate(values.begin(), values.end(), 0.0) / s.count;
  double sq = 0.0;
  for (double v : values) sq += (v - s.mean) * (v - s.mean);
  s.std = s.count > 1 ? std::sqrt(sq / (s.count - 1)) : 0.0;
  s.min = *std::min_element(values.begin(), values.end());
  s.max = *std::max_element(values.begin(), values.end());
  return s;
}

const std::vector<PaperReduction>& paper_reductions() {
  // Liang et al., Section V-B: "average ADE/FDE can be reduced by ..." for the driver simulator data set and
  // the Waymo Open Dataset (student vs teacher, vs HAI; hint + KD vs KD alone = CTF).
  static const std::vector<PaperReduction> reductions = {
      {"teacher", -34.97, -57.45, -37.42, -56.86},
      {"hai", -54.33, -70.02, -56.26, -69.60},
      {"ctf", -17.92, -29.47, -15.95, -36.80},
  };
  return reductions;
}

namespace {

std::string label_of(const CompareTable& t, const std::string& network) {
  const auto it = t.labels.find(network);
  return it == t.labels.end() ? network : it->second;
}

std::string format_cell(const Spread& s) {
  if (s.count == 0) return "–";
  char buf[96];
  if (s.count == 1) {
    std::snprintf(buf, sizeof buf, "%.3f", s.mean);
  } else {
    std::snprintf(buf, sizeof buf, "%.3f ± %.3f (%.3f–%.3f)", s.mean, s.std, s.min, s.max);
  }
  return buf;
}

/// The columns table.md shows: ADE, FDE, RMSE at 1–5 s, then every column that is not a test-set metric.
std::vector<std::string> display_columns(const CompareTable& t) {
  std::vector<std::string> out{"ade_m", "fde_m"};
  for (int s = 1; s <= kMetricSeconds; ++s) out.push_back(second_key("rmse", s));
  const auto metrics = TestSetScorer(Dataset{}).columns();
  for (const auto& c : t.columns) {
    if (std::find(metrics.begin(), metrics.end(), c) == metrics.end()) out.push_back(c);
  }
  return out;
}

std::string column_title(const std::string& c) {
  if (c == "ade_m") return "ADE [m]";
  if (c == "fde_m") return "FDE [m]";
  if (c.rfind("rmse_", 0) == 0) return "RMSE " + c.substr(5, c.find('s', 5) - 5) + " s [m]";
  if (c == "cf_ade_m") return "what-if ADE [m]";
  if (c == "cf_fde_m") return "what-if FDE [m]";
  if (c == "cf_sensitivity_r") return "plan sensitivity r";
  if (c == "cf_sensitivity_slope") return "sensitivity slope";
  return c;
}

bool present(const CompareTable& t, const std::string& network, const std::string& size) {
  return spread_of(t, network, size, "ade_m").count > 0;
}

/// Relative change of the student's mean against `versus`'s [%], NaN if either is missing.
double reduction(const CompareTable& t, const std::string& versus, const std::string& size, const std::string& col) {
  const Spread s = spread_of(t, "student", size, col), o = spread_of(t, versus, size, col);
  if (s.count == 0 || o.count == 0 || o.mean == 0.0) return std::nan("");
  return 100.0 * (s.mean - o.mean) / o.mean;
}

std::string percent(double v) {
  if (!std::isfinite(v)) return "–";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%+.1f %%", v);
  return buf;
}

std::string size_heading(const CompareTable& t, const StudentSize& z) {
  std::ostringstream out;
  out << "## Student data: ";
  if (z.label == "all") {
    out << "all of the student set";
  } else {
    out << z.label << " × the teacher set = " << z.requested_samples << " samples requested";
  }
  out << "; " << z.samples << " samples in " << z.episodes << " episodes";
  if (z.capped) out << " (**capped**: the student set holds only " << z.samples << ")";
  out << "\n\nTest set: " << t.test_samples << " samples (" << t.test_source << ").\n\n";
  return out.str();
}

}  // namespace

std::string compare_table_markdown(const CompareTable& t) {
  std::ostringstream out;
  const auto columns = display_columns(t);
  out << "# Predictor comparison\n\nEach cell: mean ± sample std (min–max) over the seeds; one value where there "
         "is one model (the teacher, the baselines).\n\n";
  for (const auto& z : t.sizes) {
    out << size_heading(t, z);
    out << "| network | models |";
    for (const auto& c : columns) out << " " << column_title(c) << " |";
    out << "\n|---|---:|";
    for (std::size_t i = 0; i < columns.size(); ++i) out << "---:|";
    out << "\n";
    for (const auto& n : t.networks) {
      if (!present(t, n, z.label)) continue;
      out << "| " << label_of(t, n) << " | " << spread_of(t, n, z.label, "ade_m").count << " |";
      for (const auto& c : columns) out << " " << format_cell(spread_of(t, n, z.label, c)) << " |";
      out << "\n";
    }
    out << "\nRelative change of the student's mean (negative = the student is better), beside the paper's "
           "(driver-simulator data set; Waymo in table.json):\n\n"
           "| student vs | ADE here | ADE paper | FDE here | FDE paper |\n|---|---:|---:|---:|---:|\n";
    for (const auto& p : paper_reductions()) {
      if (!present(t, p.versus, z.label) || !present(t, "student", z.label)) continue;
      out << "| " << label_of(t, p.versus) << " | " << percent(reduction(t, p.versus, z.label, "ade_m")) << " | "
          << percent(p.simulator_ade_percent) << " | " << percent(reduction(t, p.versus, z.label, "fde_m")) << " | "
          << percent(p.simulator_fde_percent) << " |\n";
    }
    out << "\n";
  }
  return out.str();
}

std::string compare_table_json(const CompareTable& t) {
  json sizes = json::array();
  for (const auto& z : t.sizes) {
    sizes.push_back({{"label", z.label},
                     {"fraction", z.label == "all" ? json() : json(z.fraction)},
                     {"requested_samples", z.requested_samples},
                     {"samples", z.samples},
                     {"episodes", z.episodes},
                     {"capped", z.capped}});
  }
  json models = json::array();
  for (const auto& m : t.models) {
    models.push_back({{"network", m.model.network},
                      {"label", label_of(t, m.model.network)},
                      {"size", m.model.size.empty() ? json() : json(m.model.size)},
                      {"seed", m.model.seed},
                      {"file", m.model.file.string()},
                      {"scores", m.scores}});
  }
  json summary = json::array();
  json reductions = json::array();
  for (const auto& z : t.sizes) {
    for (const auto& n : t.networks) {
      if (!present(t, n, z.label)) continue;
      json cols = json::object();
      for (const auto& c : t.columns) {
        const Spread s = spread_of(t, n, z.label, c);
        if (s.count > 0) cols[c] = {{"mean", s.mean}, {"std", s.std}, {"min", s.min}, {"max", s.max}};
      }
      summary.push_back({{"network", n},
                         {"label", label_of(t, n)},
                         {"size", z.label},
                         {"models", spread_of(t, n, z.label, "ade_m").count},
                         {"scores", cols}});
    }
    for (const auto& p : paper_reductions()) {
      if (!present(t, p.versus, z.label) || !present(t, "student", z.label)) continue;
      reductions.push_back({{"size", z.label},
                            {"student_vs", p.versus},
                            {"ade_percent", reduction(t, p.versus, z.label, "ade_m")},
                            {"fde_percent", reduction(t, p.versus, z.label, "fde_m")},
                            {"paper_simulator_ade_percent", p.simulator_ade_percent},
                            {"paper_simulator_fde_percent", p.simulator_fde_percent},
                            {"paper_waymo_ade_percent", p.waymo_ade_percent},
                            {"paper_waymo_fde_percent", p.waymo_fde_percent}});
    }
  }
  json labels = json::object();
  for (const auto& n : t.networks) labels[n] = label_of(t, n);
  return json{{"format", "iaplan-compare-predictors-table"},
              {"version", 1},
              {"test", {{"source", t.test_source}, {"samples", t.test_samples}}},
              {"networks", t.networks},
              {"labels", labels},
              {"columns", t.columns},
              {"sizes", sizes},
              {"models", models},
              {"summary", summary},
              {"reductions", reductions}}
             .dump(1) +
         "\n";
}

}  // namespace iaplan::predict
