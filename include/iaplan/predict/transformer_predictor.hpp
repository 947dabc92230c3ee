#pragma once
// The learned interaction-aware HDV predictor behind iaplan::HdvPredictor (DESIGN.md §6). Torch types stay
// in src/predict/; this header only sees plain structs.

#include "iaplan/common/prediction.hpp"
#include "iaplan/predict/config.hpp"
#include "iaplan/predict/dataset.hpp"

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace iaplan::predict {

class TransformerPredictor final : public HdvPredictor {
 public:
  /// Loads a model file written by `iaplan train` (or save()). `expected`: architecture the caller requires
  /// (nullptr: any). `threads`: torch and BLAS intra-op threads, set process-wide.
  /// Throws InputError naming the file on any problem with it (see load_model_file).
  static std::unique_ptr<TransformerPredictor> load(const std::filesystem::path& path,
                                                    const PredictorConfig* expected = nullptr, int threads = 1);
  /// An untrained network with seeded random weights and identity normalisation (tests, benchmarks).
  static std::unique_ptr<TransformerPredictor> create_untrained(const PredictorConfig& config, std::uint64_t seed,
                                                                int threads = 1);

  /// The HDV's response to each of the K plans, predicted in one batched pass (the encoder runs once per
  /// scene, the decoder over K). Positions in the predictor frame [m]. Returns kInvalidInput for no plans or
  /// non-finite inputs, kNonFinite if the network output is not finite, kModelError if evaluating the network
  /// raised; never throws. `step_uncertainty` is the attached calibration's for the scene's HDV speed (empty
  /// without one).
  PredictionResult predict(const PredictionScene& scene, const std::vector<PlanPath>& plans) const override;
  /// M scenes × K plans in one batch: the encoder over M, the decoder over M·K. A scene with non-finite
  /// input fails alone (kInvalidInput); the others are unaffected. The network runs on Eigen matrices (the
  /// same weights and float32 math as the libtorch model, several times faster at the planner's batch sizes;
  /// deterministic: equal inputs give bit-identical outputs).
  std::vector<PredictionResult> predict_many(const std::vector<PredictionScene>& scenes,
                                             const std::vector<PlanPath>& plans) const override;
  /// predict_many evaluated with libtorch's ops: the reference the Eigen path is tested and benchmarked
  /// against (equal to float rounding). Same inputs, statuses and failure rules.
  std::vector<PredictionResult> predict_many_torch(const std::vector<PredictionScene>& scenes,
                                                   const std::vector<PlanPath>& plans) const;
  std::string name() const override { return name_; }
  /// Whether a calibration is attached.
  bool has_uncertainty() const override;
  /// Attaches calibrated error regions (kHorizonPoints entries; the caller checks that they belong to this
  /// model, see pipeline::load_predictor).
  void set_step_uncertainty(std::vector<StepUncertainty> steps);
  /// Attaches regions conditioned on the HDV's speed: each scene's result gets those of its HDV's class
  /// (predict_records, one result for many records, gets the pooled ones).
  void set_error_regions(ErrorRegions regions);

  /// Predictions for `count` dataset records from `first`, each with its own ego future as the plan
  /// (evaluation; on libtorch's ops, efficient for the large batches of a data set). Same status rules as predict().
  PredictionResult predict_records(const Dataset& data, std::int64_t first, std::int64_t count) const;

  /// Writes the model (weights, architecture, normalisation, metadata) atomically to `path`.
  void save(const std::filesystem::path& path) const;

  const PredictorConfig& config() const;
  /// The per-step error covariance of the validation split stored with the model at training time (the
  /// split early stopping used, so not a calibration; empty for untrained models).
  const std::vector<Covariance2>& validation_covariance() const;
  /// Provenance JSON stored at training time ("{}" for untrained models).
  const std::string& training_json() const;

  ~TransformerPredictor() override;
  struct Impl;

 private:
  explicit TransformerPredictor(std::unique_ptr<Impl> impl, std::string name);
  std::unique_ptr<Impl> impl_;
  std::string name_;
};

}  // namespace iaplan::predict
