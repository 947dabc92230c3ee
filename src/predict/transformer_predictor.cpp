#include "iaplan/predict/transformer_predictor.hpp"

#include "fast_inference.hpp"
#include "model.hpp"

#include <algorithm>
#include <cmath>

namespace iaplan::predict {

struct TransformerPredictor::Impl {
  LoadedModel loaded;
  std::unique_ptr<FastNetwork> fast;  // the same weights as Eigen matrices (predict_many); rebuilt with them
  ErrorRegions regions;               // from an attached calibration; empty: none
};

namespace {

/// Which implementation of the network evaluates a batch.
enum class Network { kEigen, kTorch };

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
  for (const NeighbourHistory& n : scene.neighbours) {  // only observed steps are read
    for (int k = 0; k < kHistoryPoints; ++k) {
      const RoadState& s = n.history[k];
      if (n.valid[k] &&
          !(std::isfinite(s.s_m) && std::isfinite(s.d_m) && std::isfinite(s.vs_mps) && std::isfinite(s.vd_mps))) {
        return false;
      }
    }
  }
  return true;
}

constexpr std::int64_t kOutputFloats = std::int64_t{kHorizonPoints} * 2;  // one output row: 25 × (s, d)

/// `count` rows of network output (kOutputFloats floats each, contiguous, [m]) as one result; kNonFinite if
/// any value is NaN or Inf.
PredictionResult to_result(const float* rows, std::int64_t count, const std::vector<StepUncertainty>& uncertainty) {
  PredictionResult result;
  if (!std::all_of(rows, rows + count * kOutputFloats, [](float x) { return std::isfinite(x); })) {
    result.status = PredictionStatus::kNonFinite;
    result.message = "network output contains NaN or Inf";
    return result;
  }
  result.hdv.resize(static_cast<std::size_t>(count));
  for (std::int64_t i = 0; i < count; ++i) {
    for (std::int64_t t = 0; t < kHorizonPoints; ++t) {
      const float* p = rows + i * kOutputFloats + t * 2;
      result.hdv[i][t] = {static_cast<double>(p[0]), static_cast<double>(p[1])};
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

/// The plans as (K × 50) floats: each plan's 25 points (s, d) [m], interleaved (batch_from_scene's layout).
fast::Matrix plan_matrix(const std::vector<PlanPath>& plans) {
  fast::Matrix out(static_cast<Eigen::Index>(plans.size()), kOutputFloats);
  for (std::size_t i = 0; i < plans.size(); ++i) {
    for (std::size_t t = 0; t < kHorizonPoints; ++t) {
      out(i, 2 * t) = static_cast<float>(plans[i][t].s_m);
      out(i, 2 * t + 1) = static_cast<float>(plans[i][t].d_m);
    }
  }
  return out;
}

/// predict_many's batch on libtorch's ops: the encoder once per scene (`records`, M of them), h0, eps and the
/// target's state repeat_interleave'd over the K plans, the plans repeated over the M scenes, the decoder
/// over the M·K rows. Returns the contiguous (M·K, 25, 2) output [m]. Call inside c10::InferenceMode.
torch::Tensor torch_outputs(InteractionPredictor model, std::vector<float>& records, std::int64_t m_count,
                            const PredictionScene& first_scene, const std::vector<PlanPath>& plans) {
  const auto k = static_cast<std::int64_t>(plans.size());
  Batch batch = batch_from_records(torch::from_blob(records.data(), {m_count, layout::kRecordFloats}));
  Encoding enc = model->encode(batch);
  enc.h0 = enc.h0.repeat_interleave(k, 0);
  enc.eps = enc.eps.repeat_interleave(k, 0);
  auto now = batch.target_history.select(1, kHistoryPoints - 1).repeat_interleave(k, 0);
  const Batch plan_batch = batch_from_scene(first_scene, plans);
  const auto plan = plan_batch.plan.repeat({m_count, 1, 1});
  return model->decode(enc, now, plan).contiguous();
}

/// The shared body of predict_many and predict_many_torch: input checks, one batch of the finite scenes
/// through `network`, one result per scene.
std::vector<PredictionResult> predict_batch(const TransformerPredictor::Impl& impl, Network network,
                                            const std::vector<PredictionScene>& scenes,
                                            const std::vector<PlanPath>& plans) {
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
    const auto m_count = static_cast<std::int64_t>(batch_members.size());
    const auto k = static_cast<std::int64_t>(plans.size());
    // One record per scene (the encoder's input), then every scene against every plan (M × K decoder rows).
    std::vector<float> records(static_cast<std::size_t>(m_count) * layout::kRecordFloats, 0.0f);
    for (std::int64_t i = 0; i < m_count; ++i) {
      write_record(scenes[batch_members[i]], PlanPath{}, PredictedPath{}, {0, 0, 0, 0},
                   records.data() + i * layout::kRecordFloats);
    }
    const auto store = [&](const float* out) {
      for (std::int64_t i = 0; i < m_count; ++i) {
        const PredictionScene& scene = scenes[batch_members[i]];
        results[batch_members[i]] =
            to_result(out + i * k * kOutputFloats, k, impl.regions.for_speed_limit(hdv_speed_limit_mps(scene)));
      }
    };
    if (network == Network::kTorch) {
      c10::InferenceMode guard;
      const torch::Tensor out =
          torch_outputs(impl.loaded.model, records, m_count, scenes[batch_members.front()], plans);
      store(out.data_ptr<float>());
    } else {
      const fast::Matrix out = impl.fast->predict(records.data(), static_cast<int>(m_count), plan_matrix(plans));
      store(out.data());
    }
  } catch (const std::exception& e) {
    for (std::size_t m : batch_members) {
      results[m] = failure(PredictionStatus::kModelError, e.what());
    }
  }
  return results;
}

}  // namespace

TransformerPredictor::TransformerPredictor(std::unique_ptr<Impl> impl, std::string name)
    : impl_(std::move(impl)), name_(std::move(name)) {
  impl_->loaded.model->eval();
  impl_->fast = std::make_unique<FastNetwork>(impl_->loaded.model);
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
  return predict_batch(*impl_, Network::kEigen, scenes, plans);
}

std::vector<PredictionResult> TransformerPredictor::predict_many_torch(const std::vector<PredictionScene>& scenes,
                                                                       const std::vector<PlanPath>& plans) const {
  return predict_batch(*impl_, Network::kTorch, scenes, plans);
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
    const auto out = impl_->loaded.model->forward(batch_from_records(records)).contiguous();
    return to_result(out.data_ptr<float>(), count, impl_->regions.pooled);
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
  impl_->regions = ErrorRegions{};
  impl_->regions.pooled = std::move(steps);
}

void TransformerPredictor::set_error_regions(ErrorRegions regions) { impl_->regions = std::move(regions); }

bool TransformerPredictor::has_uncertainty() const { return !impl_->regions.empty(); }

const std::vector<Covariance2>& TransformerPredictor::validation_covariance() const {
  return impl_->loaded.metadata.step_covariance;
}

const PredictorConfig& TransformerPredictor::config() const { return impl_->loaded.metadata.config; }
const std::string& TransformerPredictor::training_json() const { return impl_->loaded.metadata.training_json; }

}  // namespace iaplan::predict
