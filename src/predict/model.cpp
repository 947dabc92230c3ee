#include "model.hpp"

#include "model_archive.hpp"

#include "iaplan/common/error.hpp"
#include "iaplan/common/files.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <dlfcn.h>
#include <map>
#include <sstream>

namespace iaplan::predict {

namespace fs = std::filesystem;
namespace nn = torch::nn;

namespace {

constexpr const char* kFormatName = "iaplan-predictor";
constexpr std::int64_t kFormatVersion = 1;
constexpr int kHistoryFeatures = 5;  // s, d, vs, vd, valid
constexpr int kRoadFeatures = 7;     // s, centre, left, right, speed limit, curvature, valid
constexpr double kCurvatureScale_m = 100.0;

torch::Tensor sinusoidal_encoding(int length, int dim) {
  auto pe = torch::zeros({length, dim});
  for (int pos = 0; pos < length; ++pos) {
    for (int i = 0; i < dim; ++i) {
      const double freq =
          std::pow(10000.0, -2.0 * static_cast<double>(i - i % 2) / 2.0 / dim);  // pairs share a frequency
      pe[pos][i] = (i % 2 == 0) ? std::sin(pos * freq) : std::cos(pos * freq);
    }
  }
  return pe;
}

nn::MultiheadAttention make_attention(const PredictorConfig& c) {
  return nn::MultiheadAttention(nn::MultiheadAttentionOptions(c.model_dim, c.attention_heads).dropout(c.dropout));
}

nn::LayerNorm make_norm(const PredictorConfig& c) { return nn::LayerNorm(nn::LayerNormOptions({c.model_dim})); }

}  // namespace

void set_compute_threads(int threads) {
  torch::set_num_threads(threads);
  using SetThreads = void (*)(int);
  for (const char* symbol : {"openblas_set_num_threads", "goto_set_num_threads"}) {
    if (void* f = ::dlsym(RTLD_DEFAULT, symbol)) {
      reinterpret_cast<SetThreads>(f)(threads);
      break;
    }
  }
}

torch::Tensor records_tensor(const Dataset& data) {
  return torch::from_blob(const_cast<float*>(data.records.data()), {data.samples(), layout::kRecordFloats},
                          torch::kFloat32)
      .clone();
}

Batch batch_from_records(const torch::Tensor& r) {
  const auto b = r.size(0);
  Batch batch;
  batch.ego_history = r.narrow(1, layout::kEgoHistory, int64_t{kHistoryPoints} * 4).view({b, kHistoryPoints, 4});
  batch.target_history = r.narrow(1, layout::kTargetHistory, int64_t{kHistoryPoints} * 4).view({b, kHistoryPoints, 4});
  batch.ego_valid = r.narrow(1, layout::kEgoHistoryValid, kHistoryPoints);
  batch.target_valid = r.narrow(1, layout::kTargetHistoryValid, kHistoryPoints);
  batch.plan = r.narrow(1, layout::kEgoFuture, int64_t{kHorizonPoints} * 2).view({b, kHorizonPoints, 2});
  batch.target_future = r.narrow(1, layout::kTargetFuture, int64_t{kHorizonPoints} * 2).view({b, kHorizonPoints, 2});
  batch.road = r.narrow(1, layout::kRoad, int64_t{kRoadPoints} * layout::kRoadFloats)
                   .view({b, kRoadPoints, layout::kRoadFloats});
  batch.road_valid = r.narrow(1, layout::kRoadValid, kRoadPoints);
  batch.neighbour_history = r.narrow(1, layout::kNeighbourHistory, int64_t{kMaxNeighbours} * kHistoryPoints * 4)
                                .view({b, kMaxNeighbours, kHistoryPoints, 4});
  batch.neighbour_valid = r.narrow(1, layout::kNeighbourValid, int64_t{kMaxNeighbours} * kHistoryPoints)
                              .view({b, kMaxNeighbours, kHistoryPoints});
  return batch;
}

Batch batch_from_scene(const PredictionScene& scene, const std::vector<PlanPath>& plans) {
  std::vector<float> record(layout::kRecordFloats, 0.0f);
  write_record(scene, PlanPath{}, PredictedPath{}, {0, 0, 0, 0}, record.data());
  Batch batch = batch_from_records(torch::from_blob(record.data(), {1, layout::kRecordFloats}).clone());
  const auto k = static_cast<std::int64_t>(plans.size());
  std::vector<float> plan(static_cast<std::size_t>(k) * int64_t{kHorizonPoints} * 2);
  for (std::int64_t i = 0; i < k; ++i) {
    for (int t = 0; t < kHorizonPoints; ++t) {
      plan[(i * kHorizonPoints + t) * 2] = static_cast<float>(plans[i][t].s_m);
      plan[(i * kHorizonPoints + t) * 2 + 1] = static_cast<float>(plans[i][t].d_m);
    }
  }
  batch.plan = torch::from_blob(plan.data(), {k, kHorizonPoints, 2}).clone();
  batch.target_future = torch::Tensor();
  return batch;
}

// ---------------------------------------------------------------------------------------------------------
HistoryEncoderImpl::HistoryEncoderImpl(const PredictorConfig& c) {
  embed_ = register_module("embed", nn::Linear(kHistoryFeatures, c.model_dim));
  attention_ = register_module("attention", make_attention(c));
  norm1_ = register_module("norm1", make_norm(c));
  norm2_ = register_module("norm2", make_norm(c));
  ff1_ = register_module("ff1", nn::Linear(c.model_dim, c.feedforward_dim));
  ff2_ = register_module("ff2", nn::Linear(c.feedforward_dim, c.model_dim));
  dropout_ = register_module("dropout", nn::Dropout(c.dropout));
  positional_ = sinusoidal_encoding(kHistoryPoints, c.model_dim);
}

torch::Tensor HistoryEncoderImpl::forward(const torch::Tensor& features, const torch::Tensor& valid) {
  // 1. Embedding + sinusoidal positional encoding, as (L, B, E) for MultiheadAttention (no batch_first).
  auto x = (embed_(features) + positional_.unsqueeze(0)).transpose(0, 1);
  // 2. Self-attention; only the last step's output is used, so it is the only query. The last key (now) is
  //    never masked, so no row is fully masked (a fully masked row gives NaN).
  auto mask = valid < 0.5;
  mask = torch::cat({mask.narrow(1, 0, kHistoryPoints - 1), torch::zeros({mask.size(0), 1}, mask.options())}, 1);
  auto last = x.narrow(0, kHistoryPoints - 1, 1);
  auto attended = std::get<0>(attention_->forward(last, x, x, mask, /*need_weights=*/false));
  auto y = norm1_(last + dropout_(attended));
  // 3. Position-wise FFN.
  y = norm2_(y + dropout_(ff2_(torch::relu(ff1_(y)))));
  return y.squeeze(0);
}

CrossAttentionBlockImpl::CrossAttentionBlockImpl(const PredictorConfig& c) {
  attention_ = register_module("attention", make_attention(c));
  norm1_ = register_module("norm1", make_norm(c));
  norm2_ = register_module("norm2", make_norm(c));
  ff1_ = register_module("ff1", nn::Linear(c.model_dim, c.feedforward_dim));
  ff2_ = register_module("ff2", nn::Linear(c.feedforward_dim, c.model_dim));
  dropout_ = register_module("dropout", nn::Dropout(c.dropout));
}

torch::Tensor CrossAttentionBlockImpl::forward(const torch::Tensor& query, const torch::Tensor& memory,
                                               const torch::Tensor& mask) {
  auto attended = std::get<0>(attention_->forward(query, memory, memory, mask, /*need_weights=*/false));
  auto y = norm1_(query + dropout_(attended));
  return norm2_(y + dropout_(ff2_(torch::relu(ff1_(y)))));
}

// ---------------------------------------------------------------------------------------------------------
InteractionPredictorImpl::InteractionPredictorImpl(const PredictorConfig& c) : config_(c) {
  const int e = c.model_dim;
  ego_encoder = register_module("ego_encoder", HistoryEncoder(c));
  target_encoder = register_module("target_encoder", HistoryEncoder(c));
  road_encoder = register_module(
      "road_encoder", nn::Sequential(nn::Linear(kRoadFeatures, e), nn::ReLU(), nn::Linear(e, e), nn::ReLU()));
  v2v1 = register_module("v2v1", make_attention(c));
  v2v2 = register_module("v2v2", make_attention(c));
  v2v_norm1 = register_module("v2v_norm1", make_norm(c));
  v2v_norm2 = register_module("v2v_norm2", make_norm(c));
  v2r1 = register_module("v2r1", CrossAttentionBlock(c));
  v2r2 = register_module("v2r2", CrossAttentionBlock(c));
  const int h0_dim = 6 * e;
  gate = register_module("gate", nn::Sequential(nn::Linear(h0_dim, c.gate_hidden), nn::ReLU(),
                                                nn::Linear(c.gate_hidden, 1), nn::Sigmoid()));
  h0_projection = register_module("h0_projection", nn::Linear(h0_dim, c.decoder_hidden));
  gru = register_module("gru", nn::GRUCell(nn::GRUCellOptions(c.decoder_input == "sum" ? 2 : 4, c.decoder_hidden)));
  head = register_module(
      "head", nn::Sequential(nn::Linear(c.decoder_hidden, c.head_hidden), nn::ReLU(), nn::Linear(c.head_hidden, 2)));
  pos_offset_ = register_buffer("pos_offset", torch::zeros({2}));
  pos_scale_ = register_buffer("pos_scale", torch::ones({2}));
  vel_offset_ = register_buffer("vel_offset", torch::zeros({2}));
  vel_scale_ = register_buffer("vel_scale", torch::ones({2}));
  delta_offset_ = register_buffer("delta_offset", torch::zeros({2}));
  delta_scale_ = register_buffer("delta_scale", torch::ones({2}));
  if (c.neighbours > 0) {
    neighbour_encoder = register_module("neighbour_encoder", HistoryEncoder(c));
    neighbour_relative = register_module("neighbour_relative", nn::Linear(4, e));
  }
}

void InteractionPredictorImpl::set_normalisation(const torch::Tensor& pos_offset, const torch::Tensor& pos_scale,
                                                 const torch::Tensor& vel_offset, const torch::Tensor& vel_scale,
                                                 const torch::Tensor& delta_offset, const torch::Tensor& delta_scale) {
  torch::NoGradGuard no_grad;
  pos_offset_.copy_(pos_offset);
  pos_scale_.copy_(pos_scale);
  vel_offset_.copy_(vel_offset);
  vel_scale_.copy_(vel_scale);
  delta_offset_.copy_(delta_offset);
  delta_scale_.copy_(delta_scale);
}

torch::Tensor InteractionPredictorImpl::history_features(const torch::Tensor& h, const torch::Tensor& valid) const {
  auto pos = (h.narrow(2, 0, 2) - pos_offset_) / pos_scale_;
  auto vel = (h.narrow(2, 2, 2) - vel_offset_) / vel_scale_;
  auto v = valid.unsqueeze(2);
  return torch::cat({pos * v, vel * v, v}, 2);
}

torch::Tensor InteractionPredictorImpl::road_features(const torch::Tensor& r, const torch::Tensor& valid) const {
  auto s = (r.narrow(2, 0, 1) - pos_offset_[0]) / pos_scale_[0];
  auto d = (r.narrow(2, 1, 3) - pos_offset_[1]) / pos_scale_[1];
  auto limit = (r.narrow(2, 4, 1) - vel_offset_[0]) / vel_scale_[0];
  auto curvature = r.narrow(2, 5, 1) * kCurvatureScale_m;
  auto v = valid.unsqueeze(2);
  return torch::cat({s * v, d * v, limit * v, curvature * v, v}, 2);
}

Encoding InteractionPredictorImpl::encode(const Batch& b) {
  // 1. History encoders → one feature per vehicle (B, E).
  auto ego = ego_encoder(history_features(b.ego_history, b.ego_valid), b.ego_valid);
  auto target = target_encoder(history_features(b.target_history, b.target_valid), b.target_valid);
  // 2. Road encoder over the road points → (24, B, E).
  auto road = road_encoder->forward(road_features(b.road, b.road_valid)).transpose(0, 1);
  // 3. V2V: two self-attention layers over the vehicle tokens, residual connections. Pairwise: the AV and
  //    the target. Scene encoder: also the target's first K neighbour slots (history feature + an embedding of
  //    its state relative to the target now), absent slots masked as keys; the AV and target tokens are never
  //    masked, so no row is fully masked. Only the AV and target outputs go on, so h0 keeps its size.
  auto tokens = torch::stack({ego, target}, 0);  // (2, B, E)
  torch::Tensor key_mask;                        // undefined: no mask
  if (config_.neighbours > 0) {
    const std::int64_t k = config_.neighbours;
    const auto batch = ego.size(0);
    auto history = b.neighbour_history.narrow(1, 0, k);
    auto valid = b.neighbour_valid.narrow(1, 0, k);
    auto flat_valid = valid.reshape({batch * k, kHistoryPoints});
    auto feature =
        neighbour_encoder(history_features(history.reshape({batch * k, kHistoryPoints, 4}), flat_valid), flat_valid)
            .view({batch, k, -1});
    auto present = valid.select(2, kHistoryPoints - 1) > 0.5;  // (B, K)
    if (is_training() && config_.neighbour_dropout > 0.0) {
      // Hide each present slot with probability neighbour_dropout (torch's generator: the run's seed).
      present = present.logical_and(torch::rand(present.sizes()) >= config_.neighbour_dropout);
    }
    auto presence = present.to(feature.scalar_type()).unsqueeze(2);
    auto relative = history.select(2, kHistoryPoints - 1) - b.target_history.select(1, kHistoryPoints - 1).unsqueeze(1);
    relative = torch::cat({relative.narrow(2, 0, 2) / pos_scale_, relative.narrow(2, 2, 2) / vel_scale_}, 2);
    feature = (feature + neighbour_relative(relative * presence)) * presence;
    tokens = torch::cat({tokens, feature.transpose(0, 1)}, 0);  // (2 + K, B, E)
    key_mask = torch::cat({torch::zeros({batch, 2}, present.options()), present.logical_not()}, 1);
  }
  auto v2v = v2v_norm1(tokens + std::get<0>(v2v1->forward(tokens, tokens, tokens, key_mask, false)));
  v2v = v2v_norm2(v2v + std::get<0>(v2v2->forward(v2v, v2v, v2v, key_mask, false)));
  v2v = v2v.narrow(0, 0, 2);
  // 4. V2R: two cross-attention blocks, query = V2V output, key/value = road features. A scene whose road
  //    points are all invalid attends over all (zeroed) points and its V2R output is zeroed, never NaN.
  auto mask = b.road_valid < 0.5;
  auto all_masked = mask.all(1);
  mask = mask.logical_and(all_masked.logical_not().unsqueeze(1));
  auto keep = all_masked.logical_not().to(torch::kFloat32).view({1, -1, 1});
  auto v2r = v2r1(v2v, road, mask);
  v2r = v2r2(v2r, road, mask) * keep;
  // 5. h0 = concatenation; gate eps from h0.
  const auto batch = ego.size(0);
  Encoding out;
  out.h0 =
      torch::cat({ego, target, v2v.transpose(0, 1).reshape({batch, -1}), v2r.transpose(0, 1).reshape({batch, -1})}, 1);
  out.eps = gate->forward(out.h0);
  return out;
}

torch::Tensor InteractionPredictorImpl::decode(const Encoding& enc, const torch::Tensor& target_state,
                                               const torch::Tensor& plan) {
  auto plan_n = (plan - pos_offset_) / pos_scale_;
  if (!config_.plan_input) plan_n = torch::zeros_like(plan_n);
  auto hidden = torch::tanh(h0_projection(enc.h0));
  auto pos = target_state.narrow(1, 0, 2);
  // The step every head output is added to: the data's mean step (in delta_offset_), plus, with
  // "current_velocity", the step the target's current velocity would make.
  auto step_reference = config_.step_offset == "current_velocity"
                            ? target_state.narrow(1, 2, 2) * kPredictorStep_s + delta_offset_
                            : delta_offset_.expand_as(pos);
  std::vector<torch::Tensor> steps;
  steps.reserve(kHorizonPoints);
  for (int t = 0; t < kHorizonPoints; ++t) {
    // Eq. (2): X_in(t') = eps · X_AV,planned(t') + X̂_HDV(t'−1) ("sum"), or the two terms side by side
    // ("concat": the same with untied input weights).
    auto plan_term = enc.eps * plan_n.select(1, t);
    auto own_term = (pos - pos_offset_) / pos_scale_;
    auto input = config_.decoder_input == "sum" ? plan_term + own_term : torch::cat({plan_term, own_term}, 1);
    hidden = gru(input, hidden);
    auto delta = head->forward(hidden) * delta_scale_ + step_reference;
    pos = pos + delta;
    steps.push_back(pos);
  }
  return torch::stack(steps, 1);
}

torch::Tensor InteractionPredictorImpl::forward(const Batch& batch) {
  return decode(encode(batch), batch.target_history.select(1, kHistoryPoints - 1), batch.plan);
}

torch::Tensor bounded_teacher_loss(const torch::Tensor& student, const torch::Tensor& teacher,
                                   const torch::Tensor& truth, double margin_m2) {
  auto e_student = (student - truth).pow(2).mean({1, 2});
  auto e_teacher = (teacher.detach() - truth).pow(2).mean({1, 2});
  auto active = (e_student.detach() + margin_m2 > e_teacher).to(student.scalar_type());
  return (active * e_student).mean();
}

torch::Tensor hint_loss(const torch::Tensor& student_h0, const torch::Tensor& teacher_h0) {
  return 0.5 * (student_h0 - teacher_h0.detach()).pow(2).sum(1).mean();  // Eq. (6)
}

torch::Tensor gate_loss(const torch::Tensor& student_eps, const torch::Tensor& teacher_eps) {
  return (student_eps - teacher_eps.detach()).pow(2).mean();
}

torch::Tensor scene_centred_loss(const torch::Tensor& predicted, const torch::Tensor& truth,
                                 const torch::Tensor& group_index, std::int64_t scenes) {
  const auto ones = torch::ones({predicted.size(0)}, predicted.options());
  const auto counts = torch::zeros({scenes}, predicted.options()).index_add(0, group_index, ones).clamp_min(1.0);
  const auto centred = [&](const torch::Tensor& x) {
    auto sums = torch::zeros({scenes, x.size(1), x.size(2)}, x.options()).index_add(0, group_index, x);
    return x - (sums / counts.view({scenes, 1, 1})).index_select(0, group_index);
  };
  return torch::smooth_l1_loss(centred(predicted), centred(truth));
}

torch::Tensor whatif_plans(const torch::Tensor& plan, double accel_mps2, double lateral_m) {
  const auto b = plan.size(0);
  const auto opts = plan.options();
  auto t = torch::arange(1, kHorizonPoints + 1, opts).mul(kPredictorStep_s).unsqueeze(0);  // (1, 25)
  auto accel = (torch::rand({b, 1}, opts) * 2.0 - 1.0) * accel_mps2;
  auto side = torch::randint(-1, 2, {b, 1}, opts);  // −1, 0, +1: right, none, left
  auto start = torch::rand({b, 1}, opts) * 2.0;
  auto x = ((t - start) / 3.0).clamp(0.0, 1.0);  // a 3 s lane change
  auto shape = x.pow(3) * (10.0 - 15.0 * x + 6.0 * x.pow(2));
  return plan + torch::stack({0.5 * accel * t.pow(2), side * lateral_m * shape}, 2);
}

torch::Tensor distillation_loss(const torch::Tensor& student, const torch::Tensor& teacher, const torch::Tensor& truth,
                                double weight, double margin_m2) {
  return torch::smooth_l1_loss(student, truth) + weight * bounded_teacher_loss(student, teacher, truth, margin_m2);
}

std::string parameters_fingerprint(InteractionPredictor& model) {
  std::string bytes;
  for (const auto& p : model->parameters()) {
    const auto t = p.detach().contiguous();
    bytes.append(static_cast<const char*>(t.data_ptr()), static_cast<std::size_t>(t.numel() * t.element_size()));
  }
  return fnv1a_hex(bytes);
}

std::vector<torch::Tensor> encoder_parameters(InteractionPredictor& m) {
  std::vector<torch::Tensor> out;
  for (const std::shared_ptr<nn::Module>& module : std::initializer_list<std::shared_ptr<nn::Module>>{
           m->ego_encoder.ptr(), m->target_encoder.ptr(), m->road_encoder.ptr(), m->v2v1.ptr(), m->v2v2.ptr(),
           m->v2v_norm1.ptr(), m->v2v_norm2.ptr(), m->v2r1.ptr(), m->v2r2.ptr()}) {
    for (const auto& p : module->parameters()) out.push_back(p);
  }
  if (m->neighbour_encoder) {
    for (const auto& p : m->neighbour_encoder->parameters()) out.push_back(p);
    for (const auto& p : m->neighbour_relative->parameters()) out.push_back(p);
  }
  return out;
}

std::vector<std::string> decoder_module_names() { return {"gate", "h0_projection", "gru", "head"}; }

void copy_parameters(InteractionPredictor& from, InteractionPredictor& to, const std::vector<std::string>& modules) {
  torch::NoGradGuard no_grad;
  const auto source = from->named_parameters();
  for (auto& p : to->named_parameters()) {
    const std::string module = p.key().substr(0, p.key().find('.'));
    if (!modules.empty() && std::find(modules.begin(), modules.end(), module) == modules.end()) continue;
    const torch::Tensor* value = source.find(p.key());
    assert(value != nullptr && value->sizes() == p.value().sizes());
    p.value().copy_(*value);
  }
}

void copy_normalisation(InteractionPredictor& from, InteractionPredictor& to) {
  auto b = from->named_buffers();
  to->set_normalisation(b["pos_offset"], b["pos_scale"], b["vel_offset"], b["vel_scale"], b["delta_offset"],
                        b["delta_scale"]);
}

// ---------------------------------------------------------------------------------------------------------
void save_model_file(const fs::path& path, InteractionPredictor& model, const ModelMetadata& meta) {
  torch::serialize::OutputArchive archive;
  archive.write("iaplan_format", c10::IValue(std::string(kFormatName)));
  archive.write("format_version", c10::IValue(kFormatVersion));
  archive.write("config_json", c10::IValue(to_json(meta.config)));
  archive.write("training_json", c10::IValue(meta.training_json));
  auto cov = torch::zeros({static_cast<std::int64_t>(meta.step_covariance.size()), 3}, torch::kFloat64);
  for (std::size_t i = 0; i < meta.step_covariance.size(); ++i) {
    cov[i][0] = meta.step_covariance[i].ss;
    cov[i][1] = meta.step_covariance[i].sd;
    cov[i][2] = meta.step_covariance[i].dd;
  }
  archive.write("step_covariance", cov);
  torch::serialize::OutputArchive weights;
  model->save(weights);
  archive.write("model", weights);
  std::ostringstream out;
  archive.save_to(out);
  write_file_atomic(path, out.str());
}

namespace {

/// The first non-blank line of a libtorch message, at most 200 characters (some start with a newline).
std::string first_line(const std::string& s) {
  std::size_t begin = 0;
  while (begin < s.size()) {
    const std::size_t end = std::min(s.find('\n', begin), s.size());
    const std::string line = s.substr(begin, end - begin);
    if (line.find_first_not_of(" \t\r") != std::string::npos) return line.substr(0, 200);
    begin = end + 1;
  }
  return "(no message)";
}

LoadedModel load_archive(const std::string& bytes, const std::string& name, const PredictorConfig* expected) {
  torch::serialize::InputArchive archive;
  try {
    archive.load_from(bytes.data(), bytes.size());
  } catch (const c10::Error& e) {
    throw InputError("model file '" + name + "' is not a readable model archive (truncated or not a model file): " +
                     first_line(e.what_without_backtrace()));
  }
  c10::IValue value;
  if (!archive.try_read("iaplan_format", value) || !value.isString() || value.toStringRef() != kFormatName) {
    throw InputError("model file '" + name + "' is a torch archive but not an iaplan predictor model (no '" +
                     kFormatName + "' format entry)");
  }
  if (!archive.try_read("format_version", value) || !value.isInt() || value.toInt() != kFormatVersion) {
    throw InputError("model file '" + name + "': unsupported format version (this build reads " +
                     std::to_string(kFormatVersion) + ")");
  }
  LoadedModel loaded;
  try {
    archive.read("config_json", value);
    loaded.metadata.config = predictor_config_from_json(value.toStringRef(), "model file '" + name + "'");
    if (archive.try_read("training_json", value) && value.isString())
      loaded.metadata.training_json = value.toStringRef();
    torch::Tensor cov;
    if (archive.try_read("step_covariance", cov) && cov.dim() == 2 && cov.size(1) == 3) {
      cov = cov.to(torch::kFloat64).contiguous();
      for (std::int64_t i = 0; i < cov.size(0); ++i) {
        loaded.metadata.step_covariance.push_back(
            {cov[i][0].item<double>(), cov[i][1].item<double>(), cov[i][2].item<double>()});
      }
    }
  } catch (const c10::Error& e) {
    throw InputError("model file '" + name + "': damaged metadata: " + first_line(e.what_without_backtrace()));
  }
  if (expected != nullptr) {
    const auto diff = differences(loaded.metadata.config, *expected);
    if (!diff.empty()) {
      std::string msg = "model file '" + name + "' has a different architecture than required (file vs required):";
      for (const auto& d : diff) msg += " " + d + ";";
      throw InputError(msg);
    }
  }
  loaded.model = InteractionPredictor(loaded.metadata.config);
  std::map<std::string, std::vector<std::int64_t>> shapes;
  for (const auto& p : loaded.model->named_parameters()) shapes[p.key()] = p.value().sizes().vec();
  for (const auto& p : loaded.model->named_buffers()) shapes[p.key()] = p.value().sizes().vec();
  torch::serialize::InputArchive weights;
  try {
    archive.read("model", weights);
    loaded.model->load(weights);
  } catch (const c10::Error& e) {
    throw InputError("model file '" + name + "': weights do not match its architecture " +
                     to_json(loaded.metadata.config) + ": " + first_line(e.what_without_backtrace()));
  }
  const auto check = [&](const std::string& key, const torch::Tensor& t) {
    if (t.sizes().vec() != shapes.at(key)) {
      throw InputError("model file '" + name + "': parameter '" + key + "' has shape " + c10::str(t.sizes()) +
                       ", the architecture needs " + c10::str(c10::IntArrayRef(shapes.at(key))));
    }
  };
  for (const auto& p : loaded.model->named_parameters()) check(p.key(), p.value());
  for (const auto& p : loaded.model->named_buffers()) check(p.key(), p.value());
  return loaded;
}

}  // namespace

LoadedModel load_model_file(const fs::path& path, const PredictorConfig* expected) {
  return load_model_bytes(read_file(path), path.string(), expected);  // InputError naming the file if unreadable
}

void check_model_bytes(const std::string& bytes, const std::string& name) { load_model_bytes(bytes, name); }

LoadedModel load_model_bytes(const std::string& bytes, const std::string& name, const PredictorConfig* expected) {
  check_model_container(bytes, name);  // libtorch checks no CRC: a damaged file would load silently
  try {
    return load_archive(bytes, name, expected);
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    // libtorch throws more than c10::Error: torch::jit::ErrorReport for a damaged TorchScript entry (found
    // by tests/fuzz/fuzz_model_file), std::runtime_error from its unpickler.
    throw InputError("model file '" + name + "' is damaged: libtorch cannot read it: " + first_line(e.what()));
  }
}

}  // namespace iaplan::predict
