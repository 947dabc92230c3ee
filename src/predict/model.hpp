#pragma once
// The interaction-aware transformer predictor network (paper Section III-A, DESIGN.md §6) and its model
// file. Private to predict/: the only header of the project that includes torch.

#include "iaplan/common/prediction.hpp"
#include "iaplan/predict/config.hpp"
#include "iaplan/predict/dataset.hpp"

#include <torch/torch.h>

#include <filesystem>
#include <string>
#include <vector>

namespace iaplan::predict {

/// Sets the intra-op thread count of torch and of the BLAS library under it. Debian's libtorch calls
/// OpenBLAS (pthreads build), which keeps its own thread pool that torch::set_num_threads does not limit:
/// found at run time with dlsym so another BLAS still links.
void set_compute_threads(int threads);

/// Raw inputs in physical units (metres, m/s) in the predictor frame; B = batch.
struct Batch {
  torch::Tensor ego_history;        ///< (B, 16, 4) s, d, vs, vd
  torch::Tensor target_history;     ///< (B, 16, 4)
  torch::Tensor ego_valid;          ///< (B, 16) 1 observed / 0 not
  torch::Tensor target_valid;       ///< (B, 16)
  torch::Tensor road;               ///< (B, 24, 6) s, centre_d, left_d, right_d, speed_limit, curvature
  torch::Tensor road_valid;         ///< (B, 24)
  torch::Tensor plan;               ///< (B, 25, 2) AV plan (ego future) s, d
  torch::Tensor target_future;      ///< (B, 25, 2) ground truth (undefined for inference batches)
  torch::Tensor neighbour_history;  ///< (B, 8, 16, 4) the target's neighbours (kMaxNeighbours slots)
  torch::Tensor neighbour_valid;    ///< (B, 8, 16); a slot is present where its last step is valid
};

/// The whole dataset as one (N, 432) float tensor (a copy).
torch::Tensor records_tensor(const Dataset& data);
/// Views of the fields of (B, 432) records.
Batch batch_from_records(const torch::Tensor& records);
/// One scene (batch 1) with `plans` as a (K, 25, 2) plan tensor.
Batch batch_from_scene(const PredictionScene& scene, const std::vector<PlanPath>& plans);

/// Encoder output: h0 = [AV history feature, HDV history feature, V2V tokens, V2R tokens] and the gate.
struct Encoding {
  torch::Tensor h0;   ///< (B, 6·model_dim)
  torch::Tensor eps;  ///< (B, 1) in [0, 1]
};

/// Sinusoidal positional encoding, self-attention over the history (query: the last step), FFN; the last
/// step's output is the feature.
class HistoryEncoderImpl : public torch::nn::Module {
 public:
  explicit HistoryEncoderImpl(const PredictorConfig& config);
  /// features (B, 16, 5), valid (B, 16) → (B, model_dim). The current step is never masked, so an
  /// all-invalid history still gives a finite feature.
  torch::Tensor forward(const torch::Tensor& features, const torch::Tensor& valid);
  /// The sinusoidal positional encoding added to the embedded history (16, E); a constant, not a parameter.
  const torch::Tensor& positional() const { return positional_; }

 private:
  torch::nn::Linear embed_{nullptr};
  torch::nn::MultiheadAttention attention_{nullptr};
  torch::nn::LayerNorm norm1_{nullptr}, norm2_{nullptr};
  torch::nn::Linear ff1_{nullptr}, ff2_{nullptr};
  torch::nn::Dropout dropout_{nullptr};
  torch::Tensor positional_;  // (16, E), constant
};
TORCH_MODULE(HistoryEncoder);

/// Multi-head cross-attention with residual + LayerNorm, then FFN with residual + LayerNorm.
class CrossAttentionBlockImpl : public torch::nn::Module {
 public:
  explicit CrossAttentionBlockImpl(const PredictorConfig& config);
  /// query (Lq, B, E), memory (Lk, B, E), key_padding_mask (B, Lk) bool (true = ignore; never all true).
  torch::Tensor forward(const torch::Tensor& query, const torch::Tensor& memory, const torch::Tensor& mask);

 private:
  torch::nn::MultiheadAttention attention_{nullptr};
  torch::nn::LayerNorm norm1_{nullptr}, norm2_{nullptr};
  torch::nn::Linear ff1_{nullptr}, ff2_{nullptr};
  torch::nn::Dropout dropout_{nullptr};
};
TORCH_MODULE(CrossAttentionBlock);

class InteractionPredictorImpl : public torch::nn::Module {
 public:
  explicit InteractionPredictorImpl(const PredictorConfig& config);

  /// Encoder (batch B) → h0 and eps.
  Encoding encode(const Batch& batch);
  /// Decoder: 25 chained GRU cells from h0 (B, ·); input eps·X_AV,plan(t') + X̂_HDV(t'−1) (Eq. 2, normalised
  /// positions); X̂_HDV(t) = the position of target_state (B, 4: s, d, vs, vd, the target's last history
  /// point); plan (B, 25, 2). Returns X̂_HDV (B, 25, 2) in metres.
  torch::Tensor decode(const Encoding& encoding, const torch::Tensor& target_state, const torch::Tensor& plan);
  /// encode + decode on a batch whose rows each carry their own plan.
  torch::Tensor forward(const Batch& batch);

  /// Road-frame normalisation (stored as buffers, so saved with the weights): positions, velocities and
  /// per-step displacements as (offset, scale) pairs of (s, d). With step_offset "current_velocity" the
  /// displacement pair describes the deviation of a step from the current-velocity step.
  void set_normalisation(const torch::Tensor& pos_offset, const torch::Tensor& pos_scale,
                         const torch::Tensor& vel_offset, const torch::Tensor& vel_scale,
                         const torch::Tensor& delta_offset, const torch::Tensor& delta_scale);

  const PredictorConfig& config() const { return config_; }

  // Sub-modules, public for the module-level shape tests.
  HistoryEncoder ego_encoder{nullptr}, target_encoder{nullptr};
  torch::nn::Sequential road_encoder{nullptr};
  torch::nn::MultiheadAttention v2v1{nullptr}, v2v2{nullptr};
  torch::nn::LayerNorm v2v_norm1{nullptr}, v2v_norm2{nullptr};
  CrossAttentionBlock v2r1{nullptr}, v2r2{nullptr};
  torch::nn::Sequential gate{nullptr};
  torch::nn::Linear h0_projection{nullptr};
  torch::nn::GRUCell gru{nullptr};
  torch::nn::Sequential head{nullptr};
  // The scene encoder (config().neighbours > 0 only; registered last, so a pairwise network's parameters and
  // their seeded initialisation are those of the model before the option).
  HistoryEncoder neighbour_encoder{nullptr};
  torch::nn::Linear neighbour_relative{nullptr};  ///< (Δs, Δd, Δvs, Δvd) to the target now → token offset

 private:
  torch::Tensor history_features(const torch::Tensor& history, const torch::Tensor& valid) const;
  torch::Tensor road_features(const torch::Tensor& road, const torch::Tensor& valid) const;

  PredictorConfig config_;
  torch::Tensor pos_offset_, pos_scale_, vel_offset_, vel_scale_, delta_offset_, delta_scale_;
};
TORCH_MODULE(InteractionPredictor);

/// The bounded regression loss L_T of Eq. (3), averaged over the batch: per sample, the student's mean
/// squared error e_S if e_S + margin > e_T (the teacher's), else 0. Gradients flow through the student only.
torch::Tensor bounded_teacher_loss(const torch::Tensor& student, const torch::Tensor& teacher,
                                   const torch::Tensor& truth, double margin_m2);

/// The hint loss L_gui of Eq. (6): ½‖h0_T − h0_S‖², summed over the features and averaged over the batch.
/// Gradients flow through the student only.
torch::Tensor hint_loss(const torch::Tensor& student_h0, const torch::Tensor& teacher_h0);

/// Gate regularisation (TrainingConfig::gate_weight): the mean over the batch of (eps_S − eps_T)², both
/// (B, 1). Gradients flow through the student only.
torch::Tensor gate_loss(const torch::Tensor& student_eps, const torch::Tensor& teacher_eps);

/// What-if difference loss (TrainingConfig::branch_difference_weight): SmoothL1 (β = 1 m, mean over the
/// elements) between `predicted` and `truth` (M, 25, 2) after subtracting from each its scene's mean, the
/// scene of row i being group_index[i] in [0, scenes). A per-scene offset common to all of a scene's plans
/// costs nothing: only how the response changes between the plans of one scene does.
torch::Tensor scene_centred_loss(const torch::Tensor& predicted, const torch::Tensor& truth,
                                 const torch::Tensor& group_index, std::int64_t scenes);

/// The student's regression loss of Eq. (4): SmoothL1(X̂_S, X_R) (β = 1 m, mean over the elements) +
/// What-if distillation's plans (TrainingConfig::whatif_weight): each plan (B, 25, 2) plus a speed change held
/// over the horizon, acceleration uniform in ±accel_mps2 (Δs = ½·a·t²), and with probability 2/3 a 3 s lane
/// change of ±lateral_m (quintic profile) starting uniformly within the first 2 s. Draws from torch's generator.
torch::Tensor whatif_plans(const torch::Tensor& plan, double accel_mps2, double lateral_m);

/// `weight` · L_T (bounded_teacher_loss with `margin_m2`).
torch::Tensor distillation_loss(const torch::Tensor& student, const torch::Tensor& teacher, const torch::Tensor& truth,
                                double weight, double margin_m2);

/// FNV-1a (16 hex digits) of the bytes of every parameter, in registration order: equal fingerprints mean
/// equal weights.
std::string parameters_fingerprint(InteractionPredictor& model);

/// Parameters of the modules that produce h0 (the hint stage's "guided layers").
std::vector<torch::Tensor> encoder_parameters(InteractionPredictor& model);

/// The sub-modules after h0: the gate and the decoder (h0 projection, GRU cell, head), by registered name.
std::vector<std::string> decoder_module_names();

/// Copies into `to` every parameter of `from` that belongs to one of `modules` (registered sub-module names;
/// empty: every parameter). The two networks must have the same shapes there (a programmer error otherwise).
void copy_parameters(InteractionPredictor& from, InteractionPredictor& to, const std::vector<std::string>& modules);

/// Copies the normalisation buffers of `from` into `to`.
void copy_normalisation(InteractionPredictor& from, InteractionPredictor& to);

/// What a model file holds besides the weights.
struct ModelMetadata {
  PredictorConfig config;
  std::string training_json = "{}";          ///< provenance: stage, seed, data, epochs, validation metrics
  std::vector<Covariance2> step_covariance;  ///< empty or one per horizon step (validation errors)
};

/// Writes weights, architecture, normalisation and metadata to `path` atomically.
void save_model_file(const std::filesystem::path& path, InteractionPredictor& model, const ModelMetadata& metadata);

struct LoadedModel {
  InteractionPredictor model{nullptr};
  ModelMetadata metadata;
};
/// Reads a model file; rebuilds the network from the stored architecture. `expected` (optional): the
/// architecture the caller requires. Throws InputError naming the file for: a missing/unreadable file, a
/// file that is not a torch archive (truncated, other data), a damaged archive (an entry failing its CRC-32),
/// an archive that is not an iaplan predictor, an unsupported version, an architecture entry out of range or
/// different from `expected` (listing the differing keys), and missing or mis-shaped parameters (naming them).
LoadedModel load_model_file(const std::filesystem::path& path, const PredictorConfig* expected = nullptr);
/// The same from the file's bytes (`name` stands for the file in messages). Before libtorch sees them, the
/// zip container is checked entry by entry (check_model_container: truncation, CRC-32 of the weights).
LoadedModel load_model_bytes(const std::string& bytes, const std::string& name,
                             const PredictorConfig* expected = nullptr);

}  // namespace iaplan::predict
