#include "iaplan/predict/transformer_predictor.hpp"

#include "model.hpp"

#include <cmath>

namespace iaplan::predict {

struct TransformerPredictor::Impl {
  LoadedModel loaded;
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

PredictionResult to_result(const torch::Tensor& out, const std::vector<Covariance2>& covariance) {
  PredictionResult result;
  auto x = out.to(torch::kFloat64).contiguous();
  if (!torch::isfinite(x).all().item<bool>()) {
    result.status = PredictionStatus::kNonFinite;
    result.message = "network output contains NaN or Inf";
    return result;
  }
  const auto k = x.size(0);
  const double* p = x.data_ptr<double>();
  result.hdv.resize(static_cast<std::size_t>(k));
  for (std::int64_t i = 0; i < k; ++i) {
    for (int t = 0; t < kHorizonPoints; ++t) {
      result.hdv[i][t] = {p[(i * kHorizonPoints + t) * 2], p[(i * kHorizonPoints + t) * 2 + 1]};
    }
  }
  result.step_covariance = covariance;
  return result;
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
  PredictionResult result;
  if (plans.empty()) {
    result.status = PredictionStatus::kInvalidInput;
    result.message = "no candidate plans";
    return result;
  }
  if (!scene_finite(scene)) {
    result.status = PredictionStatus::kInvalidInput;
    result.message = "scene contains NaN or Inf";
    return result;
  }
  for (const auto& plan : plans) {
    for (const auto& p : plan) {
      if (!std::isfinite(p.s_m) || !std::isfinite(p.d_m)) {
        result.status = PredictionStatus::kInvalidInput;
        result.message = "a plan contains NaN or Inf";
        return result;
      }
    }
  }
  try {
    c10::InferenceMode guard;
    auto& model = impl_->loaded.model;
    const Batch batch = batch_from_scene(scene, plans);
    const auto k = batch.plan.size(0);
    // The encoder sees only the scene: run it once and share h0 and eps across the K plans.
    Encoding enc = model->encode(batch);
    enc.h0 = enc.h0.expand({k, -1});
    enc.eps = enc.eps.expand({k, -1});
    auto now = batch.target_history.select(1, kHistoryPoints - 1).expand({k, -1});
    return to_result(model->decode(enc, now, batch.plan), impl_->loaded.metadata.step_covariance);
  } catch (const std::exception& e) {
    result.status = PredictionStatus::kModelError;
    result.message = e.what();
    return result;
  }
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
    return to_result(impl_->loaded.model->forward(batch_from_records(records)), impl_->loaded.metadata.step_covariance);
  } catch (const std::exception& e) {
    result.status = PredictionStatus::kModelError;
    result.message = e.what();
    return result;
  }
}

void TransformerPredictor::save(const std::filesystem::path& path) const {
  save_model_file(path, impl_->loaded.model, impl_->loaded.metadata);
}

const PredictorConfig& TransformerPredictor::config() const { return impl_->loaded.metadata.config; }
const std::string& TransformerPredictor::training_json() const { return impl_->loaded.metadata.training_json; }

}  // namespace iaplan::predict
