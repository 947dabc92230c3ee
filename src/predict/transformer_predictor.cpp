#include "iaplan/predict/transformer_predictor.hpp"

#include "model.hpp"

#include <cmath>

namespace iaplan::predict {

struct TransformerPredictor::Impl {
  LoadedModel loaded;
  std::vector<StepUncertainty> step_uncertainty;  // from an attached calibration; empty: none
};

namespace {

bool scene_finite(const PredictionScene& scene) {
  for (int k = 0; k < kHistoryPoints; ++k) {
    for (const auto* s : {&scene.av_history[k], &scene.hdv_history[k]}) {
      if (!std::isfinite(s->s_m) || !std::isfinite(s->d_m) || !std::isfinite(s->vs_mps) || !std::isfinite(s->vd_mps)) {
        return false;
      }
    }
  }
  for (const auto& r : scene.road) {
    if (!std::isfinite(r.s_m) || !std::isfinite(r.centre_d_m) || !std::isfinite(r.left_d_m) ||
        !std::isfinite(r.right_d_m) || !std::isfinite(r.speed_limit_mps) || !std::isfinite(r.curvature_1pm)) {
      return false;
    }
  }
  return true;
}

// Rows [first, first + count) of a (N, 25, 2) output as one result.
PredictionResult to_result(const torch::Tensor& out, std::int64_t first, std::int64_t count,
                           const std::vector<StepUncertainty>& uncertainty) {
  PredictionResult result;
  auto x = out.narrow(0, first, count).to(torch::kFloat64).contiguous();
  if (!torch::isfinite(x).all().item<bool>()) {
    result.status = PredictionStatus::kNonFinite;
    result.message = "network output contains NaN or Inf";
    return result;
  }
  const double* p = x.data_ptr<double>();
  result.hdv.resize(static_cast<std::size_t>(count));
  for (std::int64_t i = 0; i < count; ++i) {
    for (int t = 0; t < kHorizonPoints; ++t) {
      result.hdv[i][t] = {p[(i * kHorizonPoints + t) * 2], p[(i * kHorizonPoints + t) * 2 + 1]};
    }
  }
  result.step_uncertainty = uncertainty;
  return result;
}

PredictionResult failure(PredictionStatus status, const std::string& message) {
  PredictionResult result;
  result.status = status;
  result.message = message;
  return result;
}

bool plans_finite(const std::vector<PlanPath>& plans) {
  for (const auto& plan : plans) {
    for (const auto& p : plan) {
      if (!std::isfinite(p.s_m) || !std::isfinite(p.d_m)) {
        return false;
      }
    }
  }
  return true;
}

}  // namespace

TransformerPredictor::TransformerPredictor(std::unique_ptr<Impl> impl, std::string name)
    : impl_(std::move(impl)), name_(std::move(name)) {
  impl_->loaded.model->eval();
}

TransformerPredictor::~TransformerPredictor() = default;

std::unique_ptr<TransformerPredictor> TransformerPredictor::load(const std::filesystem::path& path,
                                                                 const PredictorConfig* expected, int threads) {
  set_compute_threads(threads);
  auto impl = std::make_unique<Impl>();
  impl->loaded = load_model_file(path, expected);
  return std::unique_ptr<TransformerPredictor>(
      new TransformerPredictor(std::move(impl), "transformer:" + path.filename().string()));
}

std::unique_ptr<TransformerPredictor> TransformerPredictor::create_untrained(const PredictorConfig& config,
                                                                             std::uint64_t seed, int threads) {
  set_compute_threads(threads);
  torch::manual_seed(seed);
  auto impl = std::make_unique<Impl>();
  impl->loaded.metadata.config = config;
  impl->loaded.model = InteractionPredictor(config);
  return std::unique_ptr<TransformerPredictor>(new TransformerPredictor(std::move(impl), "transformer:untrained"));
}

PredictionResult TransformerPredictor::predict(const PredictionScene& scene, const std::vector<PlanPath>& plans) const {
  return predict_many({scene}, plans).front();
}

std::vector<PredictionResult> TransformerPredictor::predict_many(const std::vector<PredictionScene>& scenes,
                                                                 const std::vector<PlanPath>& plans) const {
  std::vector<PredictionResult> results(scenes.size());
  if (scenes.empty()) {
    return results;
  }
  if (plans.empty() || !plans_finite(plans)) {
    const auto why = plans.empty() ? "no candidate plans" : "a plan contains NaN or Inf";
    std::fill(results.begin(), results.end(), failure(PredictionStatus::kInvalidInput, why));
    return results;
  }
  // Scenes with non-finite inputs get their own failure; the others go into one batch.
  std::vector<std::size_t> batch_members;
  for (std::size_t m = 0; m < scenes.size(); ++m) {
    if (scene_finite(scenes[m])) {
      batch_members.push_back(m);
    } else {
      results[m] = failure(PredictionStatus::kInvalidInput, "scene contains NaN or Inf");
    }
  }
  if (batch_members.empty()) {
    return results;
  }
  try {
    c10::InferenceMode guard;
    auto& model = impl_->loaded.model;
    const auto m_count = static_cast<std::int64_t>(batch_members.size());
    const auto k = static_cast<std::int64_t>(plans.size());
    // One record per scene (the encoder's input), then every scene against every plan (M × K decoder rows).
    std::vector<float> records(static_cast<std::size_t>(m_count) * layout::kRecordFloats, 0.0f);
    for (std::int64_t i = 0; i < m_count; ++i) {
      write_record(scenes[batch_members[i]], PlanPath{}, PredictedPath{}, {0, 0, 0, 0},
                   records.data() + i * layout::kRecordFloats);
    }
    Batch batch = batch_from_records(torch::from_blob(records.data(), {m_count, layout::kRecordFloats}));
    Encoding enc = model->encode(batch);
    enc.h0 = enc.h0.repeat_interleave(k, 0);
    enc.eps = enc.eps.repeat_interleave(k, 0);
    auto now = batch.target_history.select(1, kHistoryPoints - 1).repeat_interleave(k, 0);
    const Batch plan_batch = batch_from_scene(scenes[batch_members.front()], plans);
    const auto plan = plan_batch.plan.repeat({m_count, 1, 1});
    const torch::Tensor out = model->decode(enc, now, plan);
    for (std::int64_t i = 0; i < m_count; ++i) {
      results[batch_members[i]] = to_result(out, i * k, k, impl_->step_uncertainty);
    }
  } catch (const std::exception& e) {
    for (std::size_t m : batch_members) {
      results[m] = failure(PredictionStatus::kModelError, e.what());
    }
  }
  return results;
}

PredictionResult TransformerPredictor::predict_records(const Dataset& data, std::int64_t first,
                                                       std::int64_t count) const {
  PredictionResult result;
  if (count <= 0 || first < 0 || first + count > data.samples()) {
    result.status = PredictionStatus::kInvalidInput;
    result.message = "record range outside the dataset";
    return result;
  }
  try {
    c10::InferenceMode guard;
    auto records = torch::from_blob(const_cast<float*>(data.record(first)), {count, layout::kRecordFloats});
    return to_result(impl_->loaded.model->forward(batch_from_records(records)), 0, count, impl_->step_uncertainty);
  } catch (const std::exception& e) {
    result.status = PredictionStatus::kModelError;
    result.message = e.what();
    return result;
  }
}

void TransformerPredictor::save(const std::filesystem::path& path) const {
  save_model_file(path, impl_->loaded.model, impl_->loaded.metadata);
}

void TransformerPredictor::set_step_uncertainty(std::vector<StepUncertainty> steps) {
  impl_->step_uncertainty = std::move(steps);
}

bool TransformerPredictor::has_uncertainty() const { return !impl_->step_uncertainty.empty(); }

const std::vector<Covariance2>& TransformerPredictor::validation_covariance() const {
  return impl_->loaded.metadata.step_covariance;
}

const PredictorConfig& TransformerPredictor::config() const { return impl_->loaded.metadata.config; }
const std::string& TransformerPredictor::training_json() const { return impl_->loaded.metadata.training_json; }

}  // namespace iaplan::predict
