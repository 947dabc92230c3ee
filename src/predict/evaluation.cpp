#include "iaplan/predict/evaluation.hpp"

#include "iaplan/common/error.hpp"
#include "iaplan/predict/transformer_predictor.hpp"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <set>
#include <sstream>
#include <stdexcept>

namespace iaplan::predict {

namespace {
constexpr const char* kConstantVelocity = "constant_velocity";
constexpr const char* kConstantAcceleration = "constant_acceleration";
constexpr std::int64_t kEvaluationBatch = 512;
}  // namespace

ModelSpec parse_model_spec(const std::string& text) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == text.size()) {
    throw InputError("--model '" + text + "': expected NAME=FILE");
  }
  ModelSpec spec{text.substr(0, eq), text.substr(eq + 1)};
  if (spec.name == kConstantVelocity || spec.name == kConstantAcceleration) {
    throw InputError("--model '" + text + "': '" + spec.name + "' is a reserved baseline name");
  }
  return spec;
}

EvaluationTable evaluate_baselines(const Dataset& data) {
  MetricsAccumulator cv, ca;
  for (std::int64_t i = 0; i < data.samples(); ++i) {
    const PredictionScene scene = scene_of(data, i);
    const PredictedPath truth = target_future_of(data, i);
    cv.add(constant_velocity_prediction(scene), truth);
    ca.add(constant_acceleration_prediction(scene), truth);
  }
  EvaluationTable table;
  table.rows.emplace_back(kConstantVelocity, cv.result());
  table.rows.emplace_back(kConstantAcceleration, ca.result());
  return table;
}

TrajectoryMetrics evaluate_model(const Dataset& data, const std::filesystem::path& file, int threads) {
  const auto predictor = TransformerPredictor::load(file, nullptr, threads);
  MetricsAccumulator acc;
  for (std::int64_t first = 0; first < data.samples(); first += kEvaluationBatch) {
    const auto count = std::min(kEvaluationBatch, data.samples() - first);
    const PredictionResult result = predictor->predict_records(data, first, count);
    if (!result.ok()) {
      throw std::runtime_error("model '" + file.string() + "' failed on records " + std::to_string(first) + ".." +
                               std::to_string(first + count - 1) + ": " + to_string(result.status) + ": " +
                               result.message);
    }
    for (std::int64_t i = 0; i < count; ++i) acc.add(result.hdv[i], target_future_of(data, first + i));
  }
  return acc.result();
}

EvaluationTable evaluate_models(const Dataset& data, const std::vector<ModelSpec>& models, int threads) {
  EvaluationTable table;
  std::set<std::string> names;
  for (const auto& spec : models) {
    if (!names.insert(spec.name).second) throw InputError("--model: name '" + spec.name + "' given twice");
  }
  for (const auto& spec : models) {
    table.rows.emplace_back(spec.name, evaluate_model(data, spec.file, threads));
  }
  for (auto& row : evaluate_baselines(data).rows) table.rows.push_back(std::move(row));
  return table;
}

std::string to_markdown(const EvaluationTable& table) {
  std::ostringstream out;
  out << "| model | samples | ADE [m] | FDE [m] | RMSE 1 s | RMSE 2 s | RMSE 3 s | RMSE 4 s | RMSE 5 s |\n";
  out << "|---|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  char buf[64];
  for (const auto& [name, m] : table.rows) {
    out << "| " << name << " | " << m.samples;
    std::snprintf(buf, sizeof(buf), " | %.3f | %.3f", m.ade_m, m.fde_m);
    out << buf;
    for (double r : m.rmse_at_s) {
      std::snprintf(buf, sizeof(buf), " | %.3f", r);
      out << buf;
    }
    out << " |\n";
  }
  return out.str();
}

std::string to_json(const EvaluationTable& table) {
  nlohmann::json models = nlohmann::json::object();
  for (const auto& [name, m] : table.rows) {
    nlohmann::json ade = nlohmann::json::object(), fde = nlohmann::json::object(), rmse = nlohmann::json::object();
    for (int s = 0; s < kMetricSeconds; ++s) {
      const std::string key = std::to_string(s + 1);
      ade[key] = m.ade_at_s[s];
      fde[key] = m.fde_at_s[s];
      rmse[key] = m.rmse_at_s[s];
    }
    models[name] = {{"ade_m", m.ade_m}, {"fde_m", m.fde_m},  {"ade_at_s", ade},
                    {"fde_at_s", fde},  {"rmse_at_s", rmse}, {"samples", m.samples}};
  }
  return nlohmann::json{{"models", models}}.dump(2) + "\n";
}

}  // namespace iaplan::predict
