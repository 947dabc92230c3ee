#pragma once
// Configuration of the interaction-aware transformer predictor (DESIGN.md §6): the architecture
// (`predictor:` section) and the training schedule (`training:` section). Plain structs with defaults;
// torch stays out of this header.

#include "iaplan/config/reader.hpp"

#include <string>
#include <vector>

namespace iaplan::predict {

/// Architecture of the predictor. Stored in every model file; a model is rebuilt from it on load.
struct PredictorConfig {
  int model_dim = 32;        ///< width of every encoder feature (history, road, V2V, V2R tokens)
  int attention_heads = 2;   ///< heads of every multi-head attention; must divide model_dim
  int feedforward_dim = 64;  ///< hidden width of the encoder feed-forward blocks
  int decoder_hidden = 64;   ///< GRU cell hidden size (h0 is projected to it)
  int head_hidden = 64;      ///< hidden width of the ReLU head mapping a GRU state to a step ΔX̂
  int gate_hidden = 32;      ///< hidden width of the sigmoid gate network giving eps
  double dropout = 0.1;      ///< dropout probability in the encoders (training only)
  bool plan_input = true;    ///< false: non-interactive ablation, the AV plan input is zeroed
  /// GRU input of Eq. (2). "sum": eps·X_AV,planned(t') + X̂_HDV(t'−1) exactly as printed; "concat":
  /// [eps·X_AV,planned(t'), X̂_HDV(t'−1)]. The GRU's first operation is linear, so "sum" is "concat" with the
  /// two input weight blocks tied; untying them keeps the plan and the HDV's own position apart, which made
  /// training reliably find the interactive solution (docs/predictor.md).
  std::string decoder_input = "concat";
  /// What each decoder step's displacement is measured from. "mean": the head's output (de-normalised) is the
  /// step itself, offset by the training data's mean step. "current_velocity": the head gives the deviation
  /// from the target's current velocity, ΔX̂(t') = v_HDV(t)·Δt + head(h(t')) — constant velocity is the
  /// network's starting point, whatever the speed range of the training data (docs/predictor.md).
  std::string step_offset = "mean";
  /// Scene encoder (issue 20; not in the paper, its "future work"): how many of the target's neighbours
  /// (PredictionScene::neighbours, at most kMaxNeighbours) join the AV and the target in the V2V attention.
  /// 0: the pairwise model of the paper (model files before the option load as 0 and predict as before).
  int neighbours = 0;
  /// Scene encoder, training only: each present neighbour slot of a training window is hidden (masked as if
  /// absent) with this probability, so that the network cannot lean on one scene's exact surroundings (the
  /// scene encoder memorises them otherwise; docs/results.md). No effect at inference or with neighbours 0.
  double neighbour_dropout = 0.0;

  bool operator==(const PredictorConfig& other) const;
  bool operator!=(const PredictorConfig& other) const { return !(*this == other); }
};

/// Optimiser and schedule of `iaplan train`.
struct TrainingConfig {
  int epochs = 60;                           ///< maximum number of epochs
  int batch_size = 64;                       ///< samples per optimiser step
  double learning_rate = 1e-3;               ///< Adam initial learning rate
  double lr_decay_per_epoch = 0.96;          ///< learning rate multiplied by this after every epoch
  double weight_decay = 0.0;                 ///< Adam L2 penalty
  double grad_clip_norm = 5.0;               ///< gradient norm clip (0: off)
  int early_stopping_patience = 8;           ///< stop after this many epochs without a better validation ADE
  double validation_fraction = 0.2;          ///< share of episodes held out for validation (teacher: 80/20)
  double student_validation_fraction = 0.1;  ///< the same for the hint and distill stages (90/10)
  double distill_weight = 0.4;               ///< ν of Eq. (4), weight of the bounded teacher loss L_T
  double distill_margin_m2 = 0.0;            ///< n of Eq. (3) [m²], on the per-sample mean squared error
  /// What-if distillation (not in the paper; 0: off, Algorithm 1 as printed). The distill phase also feeds
  /// every sample with a perturbed plan (a speed change of up to ±whatif_accel_mps2 held over the horizon, and
  /// with probability 2/3 a lane change of ±whatif_lateral_m starting within 2 s) and adds
  /// whatif_weight · SmoothL1(student, teacher) on it: a data set of driven plans has one plan per scene, so
  /// the teacher's answers to other plans are the only supervision of the student's plan sensitivity.
  double whatif_weight = 0.0;
  double whatif_accel_mps2 = 2.0;
  double whatif_lateral_m = 3.5;
  /// Start weights of a fresh student network: the hint, distill and ctf recipes without --init, and the hint
  /// phase of the student recipe (whose distillation then starts from the hint model, as always).
  /// "random": the seeded random initialisation of Algorithm 1 (the default). Our deviation from it
  /// (docs/predictor.md, "Student initialisation"): "teacher_decoder" copies the teacher's gate and decoder
  /// (gate, h0 projection, GRU cell, head) and leaves the encoders random, so the hint stage fits h0_S to the
  /// input that decoder was trained on; "teacher" copies every weight. The teacher, hai and finetune recipes
  /// refuse anything but "random" (they do not build a student).
  std::string student_init = "random";
  /// Gate regularisation (not in the paper; 0: off): the distill phase adds gate_weight · mean (eps_S − eps_T)²
  /// over the batch, eps_T the frozen teacher's gate on the same scenes (gate_loss in src/predict/model.hpp).
  double gate_weight = 0.0;
  /// Counterfactual branch data sets (not in the paper; empty: none): each an `iaplan counterfactual --out` run
  /// directory (its branches/ subdirectory is read) or a data set directory. Their records (SUMO's responses to
  /// the planner's other candidate plans) are added to the training split of every phase that fits the data —
  /// the teacher loss and distillation, not the hint stage — and never to validation or to the normalisation
  /// statistics. Relative paths are relative to the working directory.
  std::vector<std::string> branch_data;
  /// What-if difference loss on the branch data (not in the paper; 0: off). Every optimiser step also takes
  /// branch_difference_scenes random scenes of training.branch_data, predicts the target's response to each of
  /// the scene's plans, and adds branch_difference_weight · SmoothL1 between the predicted and SUMO's responses
  /// after subtracting each scene's mean response from both. Only the differences between the plans of one
  /// scene enter it, so it supervises how much the plan moves the target (the counterfactual slope) and not
  /// where the target goes. Needs branch_data; applies where the branch records do (not the hint stage).
  double branch_difference_weight = 0.0;
  int branch_difference_scenes = 8;
  int threads = 1;  ///< intra-op threads (1 for a deterministic run)
};

/// The values training.student_init accepts, in the order of the help text.
std::vector<std::string> student_init_names();

/// Reads the `predictor:` keys of `section` into `config` (errors are collected in the section's document).
void read_predictor_config(config::Section section, PredictorConfig& config);
/// Reads the `training:` keys of `section` into `config`.
void read_training_config(config::Section section, TrainingConfig& config);

/// The architecture as a JSON object string (stored in model files).
std::string to_json(const PredictorConfig& config);
/// Parses what to_json wrote. Throws InputError naming `source` and the key on a malformed or incomplete
/// object or a value outside the ranges read_predictor_config accepts (so a model file cannot ask for a
/// network of unbounded size).
PredictorConfig predictor_config_from_json(const std::string& json, const std::string& source);
/// Human-readable differences `key: a vs b`, empty when equal.
std::vector<std::string> differences(const PredictorConfig& a, const PredictorConfig& b);

}  // namespace iaplan::predict
