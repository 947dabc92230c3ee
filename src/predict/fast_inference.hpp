#pragma once
// Inference of the predictor network (model.hpp) without torch ops: the same weights and the same float32
// math on Eigen matrices. Torch spends the planner's per-cycle call (M scenes × K plans, a 25-step GRU
// decoder) dispatching ~20 ops per decoder step on tensors of a few thousand floats; here the M·K decoder
// rows are the rows of matrix–matrix products. Inference only: dropout is the identity, as in eval mode.
// Private to predict/; TransformerPredictor::predict_many uses it, training and model files stay on torch.
// The matrix products go to the BLAS libtorch links (OpenBLAS, whose kernels use the CPU's AVX2/FMA, while
// the project is compiled for SSE2): fast_inference.cpp alone is compiled with EIGEN_USE_BLAS.

#include "model.hpp"

#include <Eigen/Core>

namespace iaplan::predict {

namespace fast {

/// Float32 row-major matrix; rows are batch rows or sequence positions, as the leading tensor dimension.
using Matrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using RowVector = Eigen::Matrix<float, 1, Eigen::Dynamic>;
/// A key padding mask: true = the key is ignored (torch's key_padding_mask); empty = no mask.
using KeyMask = Eigen::Array<bool, 1, Eigen::Dynamic>;

/// torch::nn::Linear: y = x·Wᵀ + b on the rows of x.
struct Linear {
  Matrix weight_t;  ///< Wᵀ, (in × out)
  RowVector bias;   ///< (out)
  /// x (rows × in) → y (rows × out).
  Matrix operator()(const Matrix& x) const;
  /// The same into `y` (already sized rows × out), without allocating: a GEMM.
  void apply(const Matrix& x, Matrix& y) const;
  /// apply() for a layer with a few outputs (the head's 2): one matrix–vector product per output column.
  void apply_few_outputs(const Matrix& x, Matrix& y) const;
};

/// torch::nn::LayerNorm over the columns (eps 1e-5, elementwise affine).
struct LayerNorm {
  RowVector weight, bias;
  /// Every row of x normalised: (x − mean) / √(biased variance + eps) · weight + bias.
  Matrix operator()(const Matrix& x) const;
};

/// torch::nn::MultiheadAttention (no bias_k/bias_v, no zero attention, no dropout): in_proj split into the
/// query, key and value projections, queries scaled by 1/√head_dim, softmax over the keys, out_proj.
struct Attention {
  Linear query, key, value, out;
  int heads = 1;
  /// query (Lq × E), memory (Lk × E) as key and value; `ignore` (Lk) true = masked key (−∞ score), empty =
  /// none; never all true. Returns (Lq × E).
  Matrix operator()(const Matrix& query, const Matrix& memory, const KeyMask& ignore) const;
};

/// HistoryEncoderImpl: embedding + positional encoding, self-attention with the last step as the only query,
/// residual + LayerNorm, FFN with residual + LayerNorm.
struct HistoryEncoder {
  Linear embed;
  Attention attention;
  LayerNorm norm1, norm2;
  Linear ff1, ff2;
  Matrix positional;  ///< (16 × E)
  /// features (16 × 5, history_features), valid (16 floats, 1 observed) → the last step's feature (1 × E).
  Matrix operator()(const Matrix& features, const float* valid) const;
};

/// CrossAttentionBlockImpl: cross-attention, residual + LayerNorm, FFN, residual + LayerNorm.
struct CrossAttentionBlock {
  Attention attention;
  LayerNorm norm1, norm2;
  Linear ff1, ff2;
  /// query (Lq × E), memory (Lk × E), `ignore` as Attention's → (Lq × E).
  Matrix operator()(const Matrix& query, const Matrix& memory, const KeyMask& ignore) const;
};

/// torch::nn::GRUCell, gates stacked (r, z, n) in the weights.
struct GruCell {
  Linear input_gates;   ///< W_ih, b_ih: (I → 3H), I = 2 or 4
  Linear hidden_gates;  ///< W_hh, b_hh: (H → 3H)
  /// Scratch of one step: one row of input-gate pre-activations (1 × 3H), the hidden-gate ones (rows × 3H).
  struct Work {
    Matrix input_gates, hidden_gates;
  };
  /// One step on every row: hidden (rows × H) ← GRU(input (rows × I), hidden). `work` is resized as needed.
  void step(const Matrix& input, Matrix& hidden, Work& work) const;
};

}  // namespace fast

/// Encoder output of M scenes (the counterpart of Encoding).
struct FastEncoding {
  fast::Matrix h0;   ///< (M × 6·model_dim)
  fast::Matrix eps;  ///< (M × 1) in [0, 1]
};

/// The network of an InteractionPredictor as Eigen matrices, copied once; evaluates what
/// InteractionPredictorImpl::encode and ::decode do in eval mode. Immutable after construction, so const calls
/// may run concurrently. Deterministic: equal inputs give bit-identical outputs.
class FastNetwork {
 public:
  /// Copies every parameter and normalisation buffer of `model`. Throws std::logic_error if the network lacks
  /// a parameter it should have (a programmer error: the modules of model.cpp changed).
  explicit FastNetwork(const InteractionPredictor& model);

  /// Encoder over `scenes` records (layout::kRecordFloats floats each, contiguous, as write_record writes
  /// them; only the history and road fields are read) → h0 and eps per scene.
  FastEncoding encode(const float* records, int scenes) const;
  /// Decoder: every scene m of `encoding` against every plan k, in rows m·K + k (predict_many's order).
  /// target_state (M × 4): each scene's target state now (s, d [m], vs, vd [m/s]); plans (K × 50): each plan's
  /// 25 points (s, d) [m], interleaved. Returns (M·K × 50): the predicted target positions (s, d) [m] per step.
  fast::Matrix decode(const FastEncoding& encoding, const fast::Matrix& target_state, const fast::Matrix& plans) const;
  /// encode + decode of `scenes` records against the K plans: (M·K × 50) [m], as decode.
  fast::Matrix predict(const float* records, int scenes, const fast::Matrix& plans) const;

 private:
  /// encode for one record → its h0 (1 × 6E).
  fast::Matrix encode_scene(const float* record) const;
  /// InteractionPredictorImpl::history_features of one vehicle: history (16 × (s, d, vs, vd)), valid (16)
  /// → (16 × 5) normalised features.
  fast::Matrix history_features(const float* history, const float* valid) const;
  /// InteractionPredictorImpl::road_features: road (24 × 6 fields), valid (24) → (24 × 7) features.
  fast::Matrix road_features(const float* road, const float* valid) const;
  /// Scratch of head_step: the head's hidden layer (rows × head_hidden) and its output (rows × 2).
  struct HeadWork {
    fast::Matrix hidden, delta;
  };
  /// The head on every row of the GRU state `hidden` → work.delta, the de-normalised step (s, d) [m] without
  /// its reference step.
  void head_step(const fast::Matrix& hidden, HeadWork& work) const;

  PredictorConfig config_;
  fast::HistoryEncoder ego_encoder_, target_encoder_;
  fast::Linear road1_, road2_;
  fast::Attention v2v1_, v2v2_;
  fast::LayerNorm v2v_norm1_, v2v_norm2_;
  fast::CrossAttentionBlock v2r1_, v2r2_;
  fast::Linear gate1_, gate2_;
  fast::Linear h0_projection_;
  fast::GruCell gru_;
  fast::Linear head1_, head2_;
  fast::HistoryEncoder neighbour_encoder_;  ///< config_.neighbours > 0 only
  fast::Linear neighbour_relative_;
  fast::RowVector pos_offset_, pos_scale_, vel_offset_, vel_scale_, delta_offset_, delta_scale_;  // (2) each
};

}  // namespace iaplan::predict
