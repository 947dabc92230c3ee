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
  /// non-finite inputs, kNonFinite if the network output is not finite, kModelError if torch raised; never
  /// throws. `step_covariance` is the per-step validation error covariance stored with the model, if any.
  PredictionResult predict(const PredictionScene& scene, const std::vector<PlanPath>& plans) const override;
  std::string name() const override { return name_; }

  /// Predictions for `count` dataset records from `first`, each with its own ego future as the plan
  /// (evaluation). Same status rules as predict().
  PredictionResult predict_records(const Dataset& data, std::int64_t first, std::int64_t count) const;

  /// Writes the model (weights, architecture, normalisation, metadata) atomically to `path`.
  void save(const std::filesystem::path& path) const;

  const PredictorConfig& config() const;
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
