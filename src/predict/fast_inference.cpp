#include "fast_inference.hpp"

#include <cmath>
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <string>

namespace iaplan::predict {

namespace {

using fast::Matrix;

constexpr float kLayerNormEps = 1e-5f;  // torch::nn::LayerNormOptions' default

/// ReLU. Eigen's max keeps a NaN of its first operand, so a NaN propagates as through torch::relu.
Matrix relu(const Matrix& x) { return x.cwiseMax(0.0f); }

/// Softmax over each row in place (torch::softmax(dim = −1)): a −∞ entry gets weight 0.
void softmax_rows(Matrix& x) {
  for (Eigen::Index i = 0; i < x.rows(); ++i) {
    auto row = x.row(i).array();
    row = (row - row.maxCoeff()).exp();
    row /= row.sum();
  }
}

}  // namespace

namespace fast {

Matrix Linear::operator()(const Matrix& x) const {
  Matrix y(x.rows(), weight_t.cols());
  apply(x, y);
  return y;
}

void Linear::apply(const Matrix& x, Matrix& y) const {
  y.rowwise() = bias;
  y.noalias() += x * weight_t;  // one GEMM accumulating onto the bias
}

void Linear::apply_few_outputs(const Matrix& x, Matrix& y) const {
  for (Eigen::Index c = 0; c < y.cols(); ++c) {
    y.col(c).setConstant(bias(c));
    y.col(c).noalias() += x * weight_t.col(c);  // a matrix–vector product per output
  }
}

Matrix LayerNorm::operator()(const Matrix& x) const {
  // at::layer_norm: (x − mean) / √(biased variance + eps) · weight + bias, per row.
  Matrix y(x.rows(), x.cols());
  const float n = static_cast<float>(x.cols());
  for (Eigen::Index i = 0; i < x.rows(); ++i) {
    const float mean = x.row(i).sum() / n;
    const auto centred = x.row(i).array() - mean;
    const float variance = centred.square().sum() / n;
    const float inverse_std = 1.0f / std::sqrt(variance + kLayerNormEps);
    y.row(i) = (centred * inverse_std * weight.array() + bias.array()).matrix();
  }
  return y;
}

Matrix Attention::operator()(const Matrix& query_in, const Matrix& memory, const KeyMask& ignore) const {
  // multi_head_attention_forward (torch/nn/functional/activation.h): q = (x·W_qᵀ + b_q) · scaling, per head
  // softmax(q·kᵀ with masked keys at −∞)·v, heads side by side, out_proj.
  const Eigen::Index head_dim = query.weight_t.cols() / heads;
  const float scaling = static_cast<float>(1.0 / std::sqrt(static_cast<double>(head_dim)));
  const Matrix q = query(query_in) * scaling;
  const Matrix k = key(memory);
  const Matrix v = value(memory);
  Matrix attended(query_in.rows(), q.cols());
  for (int h = 0; h < heads; ++h) {
    Matrix scores = q.middleCols(h * head_dim, head_dim) * k.middleCols(h * head_dim, head_dim).transpose();
    for (Eigen::Index j = 0; j < ignore.size(); ++j) {
      if (ignore(j)) scores.col(j).setConstant(-std::numeric_limits<float>::infinity());
    }
    softmax_rows(scores);
    attended.middleCols(h * head_dim, head_dim).noalias() = scores * v.middleCols(h * head_dim, head_dim);
  }
  return out(attended);
}

Matrix HistoryEncoder::operator()(const Matrix& features, const float* valid) const {
  // 1. Embedding + sinusoidal positional encoding (16 × E).
  Matrix x = embed(features);
  x += positional;
  // 2. Self-attention with the last step as the only query; the last key (now) is never masked.
  KeyMask ignore(kHistoryPoints);
  for (int i = 0; i < kHistoryPoints; ++i) ignore(i) = i < kHistoryPoints - 1 && valid[i] < 0.5f;
  const Matrix last = x.bottomRows(1);
  Matrix y = norm1(last + attention(last, x, ignore));
  // 3. Position-wise FFN.
  return norm2(y + ff2(relu(ff1(y))));
}

Matrix CrossAttentionBlock::operator()(const Matrix& query, const Matrix& memory, const KeyMask& ignore) const {
  const Matrix y = norm1(query + attention(query, memory, ignore));
  return norm2(y + ff2(relu(ff1(y))));
}

void GruCell::step(const Matrix& input, Matrix& hidden, Work& work) const {
  // at::gru_cell: gates (r, z, n) = chunks of x·W_ihᵀ + b_ih and h·W_hhᵀ + b_hh;
  // r, z = σ(i_rz + h_rz), n = tanh(i_n + r ∘ h_n), h' = (h − n) ∘ z + n.
  const Eigen::Index h = hidden.cols();
  work.hidden_gates.resize(hidden.rows(), 3 * h);
  hidden_gates.apply(hidden, work.hidden_gates);  // the one GEMM of the step
  work.input_gates.resize(1, 3 * h);
  for (Eigen::Index i = 0; i < hidden.rows(); ++i) {  // the rest row by row, in cache
    auto gi = work.input_gates.row(0).array();
    gi = input_gates.bias.array();
    for (Eigen::Index c = 0; c < input.cols(); ++c) gi += input(i, c) * input_gates.weight_t.row(c).array();
    // In place in the row of hidden-gate values: its (r, z) part becomes the gates, its n part the candidate.
    auto gh = work.hidden_gates.row(i).array();
    gh.head(2 * h) = (gi.head(2 * h) + gh.head(2 * h)).logistic();
    gh.tail(h) = (gi.tail(h) + gh.head(h) * gh.tail(h)).tanh();
    hidden.row(i).array() = (hidden.row(i).array() - gh.tail(h)) * gh.segment(h, h) + gh.tail(h);
  }
}

}  // namespace fast

// ---------------------------------------------------------------------------------------------------------
namespace {

using fast::RowVector;

constexpr int kHistoryFeatures = 5;  // s, d, vs, vd, valid (model.cpp)
constexpr int kRoadFeatures = 7;     // s, centre, left, right, speed limit, curvature, valid
constexpr float kCurvatureScale_m = 100.0f;
constexpr std::ptrdiff_t kTargetNow = layout::kTargetHistory + std::ptrdiff_t{kHistoryPoints - 1} * 4;  // in a record

/// The network's parameters and buffers by their dotted names ("v2r1.attention.in_proj_weight").
struct Tensors {
  torch::OrderedDict<std::string, torch::Tensor> parameters, buffers;

  /// The tensor named `key` as contiguous float32. Throws std::logic_error if there is none.
  torch::Tensor get(const std::string& key) const {
    const torch::Tensor* t = parameters.find(key);
    if (t == nullptr) t = buffers.find(key);
    if (t == nullptr) throw std::logic_error("fast inference: the network has no tensor '" + key + "'");
    return t->detach().to(torch::kFloat32).contiguous();
  }
};

/// A 2-D tensor as a matrix.
Matrix to_matrix(const torch::Tensor& t) { return Eigen::Map<const Matrix>(t.data_ptr<float>(), t.size(0), t.size(1)); }

/// A 1-D tensor as a row vector.
RowVector to_row(const torch::Tensor& t) { return Eigen::Map<const RowVector>(t.data_ptr<float>(), t.numel()); }

/// A layer y = x·Wᵀ + b from W (out × in) and b.
fast::Linear make_linear(const Matrix& weight, const RowVector& bias) { return {weight.transpose(), bias}; }

/// nn::Linear at `prefix` (prefix.weight, prefix.bias).
fast::Linear load_linear(const Tensors& w, const std::string& prefix) {
  return make_linear(to_matrix(w.get(prefix + ".weight")), to_row(w.get(prefix + ".bias")));
}

/// nn::LayerNorm at `prefix` (its elementwise affine weight and bias).
fast::LayerNorm load_norm(const Tensors& w, const std::string& prefix) {
  return {to_row(w.get(prefix + ".weight")), to_row(w.get(prefix + ".bias"))};
}

/// nn::MultiheadAttention at `prefix`: in_proj_weight (3E × E) and in_proj_bias (3E) split into q, k, v.
fast::Attention load_attention(const Tensors& w, const std::string& prefix, int heads) {
  const Matrix in_weight = to_matrix(w.get(prefix + ".in_proj_weight"));
  const RowVector in_bias = to_row(w.get(prefix + ".in_proj_bias"));
  const Eigen::Index e = in_weight.cols();
  fast::Attention a;
  a.query = make_linear(in_weight.topRows(e), in_bias.head(e));
  a.key = make_linear(in_weight.middleRows(e, e), in_bias.segment(e, e));
  a.value = make_linear(in_weight.bottomRows(e), in_bias.tail(e));
  a.out = load_linear(w, prefix + ".out_proj");
  a.heads = heads;
  return a;
}

/// HistoryEncoderImpl at `prefix`, with its constant positional encoding.
fast::HistoryEncoder load_history_encoder(const Tensors& w, const std::string& prefix, int heads,
                                          const torch::Tensor& positional) {
  return {load_linear(w, prefix + ".embed"),
          load_attention(w, prefix + ".attention", heads),
          load_norm(w, prefix + ".norm1"),
          load_norm(w, prefix + ".norm2"),
          load_linear(w, prefix + ".ff1"),
          load_linear(w, prefix + ".ff2"),
          to_matrix(positional.detach().to(torch::kFloat32).contiguous())};
}

/// CrossAttentionBlockImpl at `prefix`.
fast::CrossAttentionBlock load_cross_block(const Tensors& w, const std::string& prefix, int heads) {
  return {load_attention(w, prefix + ".attention", heads), load_norm(w, prefix + ".norm1"),
          load_norm(w, prefix + ".norm2"), load_linear(w, prefix + ".ff1"), load_linear(w, prefix + ".ff2")};
}

/// Rows i·count … i·count + count − 1 of the result hold row i of `x` (torch's repeat_interleave).
Matrix repeat_rows(const Matrix& x, Eigen::Index count) {
  Matrix y(x.rows() * count, x.cols());
  for (Eigen::Index i = 0; i < x.rows(); ++i) y.middleRows(i * count, count).rowwise() = x.row(i);
  return y;
}

}  // namespace

FastNetwork::FastNetwork(const InteractionPredictor& model) : config_(model->config()) {
  torch::NoGradGuard no_grad;
  const Tensors w{model->named_parameters(), model->named_buffers()};
  const int heads = config_.attention_heads;
  ego_encoder_ = load_history_encoder(w, "ego_encoder", heads, model->ego_encoder->positional());
  target_encoder_ = load_history_encoder(w, "target_encoder", heads, model->target_encoder->positional());
  road1_ = load_linear(w, "road_encoder.0");
  road2_ = load_linear(w, "road_encoder.2");
  v2v1_ = load_attention(w, "v2v1", heads);
  v2v2_ = load_attention(w, "v2v2", heads);
  v2v_norm1_ = load_norm(w, "v2v_norm1");
  v2v_norm2_ = load_norm(w, "v2v_norm2");
  v2r1_ = load_cross_block(w, "v2r1", heads);
  v2r2_ = load_cross_block(w, "v2r2", heads);
  gate1_ = load_linear(w, "gate.0");
  gate2_ = load_linear(w, "gate.2");
  h0_projection_ = load_linear(w, "h0_projection");
  gru_.input_gates = make_linear(to_matrix(w.get("gru.weight_ih")), to_row(w.get("gru.bias_ih")));
  gru_.hidden_gates = make_linear(to_matrix(w.get("gru.weight_hh")), to_row(w.get("gru.bias_hh")));
  head1_ = load_linear(w, "head.0");
  head2_ = load_linear(w, "head.2");
  pos_offset_ = to_row(w.get("pos_offset"));
  pos_scale_ = to_row(w.get("pos_scale"));
  vel_offset_ = to_row(w.get("vel_offset"));
  vel_scale_ = to_row(w.get("vel_scale"));
  delta_offset_ = to_row(w.get("delta_offset"));
  delta_scale_ = to_row(w.get("delta_scale"));
  if (config_.neighbours > 0) {
    neighbour_encoder_ = load_history_encoder(w, "neighbour_encoder", heads, model->neighbour_encoder->positional());
    neighbour_relative_ = load_linear(w, "neighbour_relative");
  }
}

Matrix FastNetwork::history_features(const float* history, const float* valid) const {
  // InteractionPredictorImpl::history_features: [pos·v, vel·v, v], positions and velocities normalised.
  Matrix f(kHistoryPoints, kHistoryFeatures);
  for (Eigen::Index i = 0; i < kHistoryPoints; ++i) {
    const float* h = history + i * 4;
    const float v = valid[i];
    for (int c = 0; c < 2; ++c) {
      f(i, c) = (h[c] - pos_offset_(c)) / pos_scale_(c) * v;
      f(i, 2 + c) = (h[2 + c] - vel_offset_(c)) / vel_scale_(c) * v;
    }
    f(i, 4) = v;
  }
  return f;
}

Matrix FastNetwork::road_features(const float* road, const float* valid) const {
  // InteractionPredictorImpl::road_features: [s, centre, left, right, limit, curvature·100]·v and v.
  Matrix f(kRoadPoints, kRoadFeatures);
  for (Eigen::Index i = 0; i < kRoadPoints; ++i) {
    const float* r = road + i * layout::kRoadFloats;
    const float v = valid[i];
    f(i, 0) = (r[0] - pos_offset_(0)) / pos_scale_(0) * v;
    for (int c = 1; c < 4; ++c) f(i, c) = (r[c] - pos_offset_(1)) / pos_scale_(1) * v;
    f(i, 4) = (r[4] - vel_offset_(0)) / vel_scale_(0) * v;
    f(i, 5) = r[5] * kCurvatureScale_m * v;
    f(i, 6) = v;
  }
  return f;
}

Matrix FastNetwork::encode_scene(const float* record) const {
  // InteractionPredictorImpl::encode for one scene; returns h0 (1 × 6E).
  // 1. History encoders → one feature per vehicle (1 × E).
  const float* ego_valid = record + layout::kEgoHistoryValid;
  const float* target_valid = record + layout::kTargetHistoryValid;
  const Matrix ego = ego_encoder_(history_features(record + layout::kEgoHistory, ego_valid), ego_valid);
  const Matrix target = target_encoder_(history_features(record + layout::kTargetHistory, target_valid), target_valid);
  // 2. Road encoder over the road points (24 × E).
  const float* road_valid = record + layout::kRoadValid;
  const Matrix road = relu(road2_(relu(road1_(road_features(record + layout::kRoad, road_valid)))));
  // 3. V2V: two self-attention layers over the vehicle tokens, residual connections: the AV and the target,
  //    and with the scene encoder the first K neighbour slots (absent ones masked as keys, their tokens zero).
  const int k = config_.neighbours;
  Matrix tokens = Matrix::Zero(2 + k, ego.cols());
  tokens.row(0) = ego;
  tokens.row(1) = target;
  fast::KeyMask ignore_tokens;
  if (k > 0) {
    ignore_tokens = fast::KeyMask::Constant(2 + k, false);
    const float* target_now = record + layout::kTargetHistory + std::ptrdiff_t{4} * (kHistoryPoints - 1);
    for (int n = 0; n < k; ++n) {
      const float* history = record + layout::kNeighbourHistory + std::ptrdiff_t{n} * kHistoryPoints * 4;
      const float* valid = record + layout::kNeighbourValid + std::ptrdiff_t{n} * kHistoryPoints;
      if (valid[kHistoryPoints - 1] < 0.5f) {
        ignore_tokens(2 + n) = true;
        continue;
      }
      const float* now = history + std::ptrdiff_t{4} * (kHistoryPoints - 1);
      Matrix relative(1, 4);
      for (int c = 0; c < 2; ++c) {
        relative(0, c) = (now[c] - target_now[c]) / pos_scale_(c);
        relative(0, 2 + c) = (now[2 + c] - target_now[2 + c]) / vel_scale_(c);
      }
      tokens.row(2 + n) = neighbour_encoder_(history_features(history, valid), valid) + neighbour_relative_(relative);
    }
  }
  Matrix v2v = v2v_norm1_(tokens + v2v1_(tokens, tokens, ignore_tokens));
  v2v = v2v_norm2_(v2v + v2v2_(v2v, v2v, ignore_tokens));
  if (k > 0) v2v = Matrix(v2v.topRows(2));  // only the AV and target tokens go on
  // 4. V2R: two cross-attention blocks over the road; all road points invalid: attend over all of them and
  //    zero the output.
  fast::KeyMask ignore(kRoadPoints);
  for (int i = 0; i < kRoadPoints; ++i) ignore(i) = road_valid[i] < 0.5f;
  const bool all_masked = ignore.all();
  if (all_masked) ignore.setConstant(false);
  Matrix v2r = v2r1_(v2v, road, ignore);
  v2r = v2r2_(v2r, road, ignore) * (all_masked ? 0.0f : 1.0f);
  // 5. h0 = [ego, target, V2V tokens, V2R tokens].
  Matrix h0(1, 6 * ego.cols());
  h0 << ego, target, v2v.row(0), v2v.row(1), v2r.row(0), v2r.row(1);
  return h0;
}

FastEncoding FastNetwork::encode(const float* records, int scenes) const {
  // InteractionPredictorImpl::encode over the scenes, one at a time (M is 1–3; the decoder is the cost).
  FastEncoding out;
  out.h0.resize(scenes, 6 * Eigen::Index{config_.model_dim});
  for (int m = 0; m < scenes; ++m) out.h0.row(m) = encode_scene(records + std::size_t{layout::kRecordFloats} * m);
  // The gate: eps = σ(Linear(ReLU(Linear(h0)))).
  out.eps = gate2_(relu(gate1_(out.h0))).array().logistic().matrix();
  return out;
}

void FastNetwork::head_step(const Matrix& hidden, HeadWork& work) const {
  // head: Linear → ReLU → Linear, then de-normalised: head(h) · delta_scale.
  work.hidden.resize(hidden.rows(), head1_.weight_t.cols());
  work.delta.resize(hidden.rows(), 2);
  head1_.apply(hidden, work.hidden);
  work.hidden = work.hidden.cwiseMax(0.0f);  // ReLU, as relu()
  head2_.apply_few_outputs(work.hidden, work.delta);
  work.delta.array().rowwise() *= delta_scale_.array();
}

Matrix FastNetwork::decode(const FastEncoding& encoding, const Matrix& target_state, const Matrix& plans) const {
  // InteractionPredictorImpl::decode on the M·K rows of predict_many (h0, eps, state repeat_interleave'd
  // over the K plans, the plans repeated over the M scenes).
  const Eigen::Index scenes = encoding.h0.rows(), k = plans.rows(), rows = scenes * k;
  Matrix plan_normalised(k, 2 * kHorizonPoints);
  for (Eigen::Index t = 0; t < kHorizonPoints; ++t) {
    plan_normalised.middleCols(2 * t, 2) =
        ((plans.middleCols(2 * t, 2).rowwise() - pos_offset_).array().rowwise() / pos_scale_.array()).matrix();
  }
  if (!config_.plan_input) plan_normalised.setZero();
  Matrix hidden = repeat_rows(h0_projection_(encoding.h0).array().tanh().matrix(), k);
  Matrix pos = repeat_rows(target_state.leftCols(2), k);
  // The step every head output is added to: the data's mean step, plus with "current_velocity" the step of
  // the target's current velocity.
  Matrix step_reference = Matrix::Zero(rows, 2);
  if (config_.step_offset == "current_velocity") {
    step_reference = repeat_rows(target_state.rightCols(2), k) * static_cast<float>(kPredictorStep_s);
  }
  step_reference.rowwise() += delta_offset_;
  const bool sum = config_.decoder_input == "sum";
  Matrix input(rows, sum ? 2 : 4), out(rows, 2 * kHorizonPoints);
  fast::GruCell::Work work;
  HeadWork head_work;
  for (Eigen::Index t = 0; t < kHorizonPoints; ++t) {
    // Eq. (2): eps · X_AV,planned(t') and X̂_HDV(t'−1), summed ("sum") or side by side ("concat").
    const Matrix own = ((pos.rowwise() - pos_offset_).array().rowwise() / pos_scale_.array()).matrix();
    for (Eigen::Index m = 0; m < scenes; ++m) {
      const auto plan_term = plan_normalised.middleCols(2 * t, 2) * encoding.eps(m, 0);
      if (sum) {
        input.middleRows(m * k, k) = plan_term + own.middleRows(m * k, k);
      } else {
        input.block(m * k, 0, k, 2) = plan_term;
        input.block(m * k, 2, k, 2) = own.middleRows(m * k, k);
      }
    }
    gru_.step(input, hidden, work);
    head_step(hidden, head_work);
    pos += head_work.delta + step_reference;
    out.middleCols(2 * t, 2) = pos;
  }
  return out;
}

Matrix FastNetwork::predict(const float* records, int scenes, const Matrix& plans) const {
  // The target's state now: the last point of its history (InteractionPredictorImpl::forward).
  Matrix target_state(scenes, 4);
  for (int m = 0; m < scenes; ++m) {
    const float* now = records + std::size_t{layout::kRecordFloats} * m + kTargetNow;
    target_state.row(m) = Eigen::Map<const RowVector>(now, 4);
  }
  return decode(encode(records, scenes), target_state, plans);
}

}  // namespace iaplan::predict
