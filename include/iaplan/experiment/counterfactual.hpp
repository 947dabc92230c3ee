#pragma once
// `iaplan counterfactual`: what-if evaluation of the predictors against SUMO re-simulation over many scenes
// (pipeline/counterfactual.hpp does one scene; docs/experiments.md describes the method). Scenes run in worker
// processes (libsumo: one simulation per process), each writing DIR/.parts/scene<k>.json; the parent then
// writes, atomically:
//   DIR/branches.csv   one row per (scene, plan, model): ADE, FDE and the target's true response
//   DIR/summary.md     per model: ADE/FDE with spread, plan sensitivity (Pearson r), the worst plans
//   DIR/summary.json   the same numbers under stable keys
//   DIR/manifest.json  config hash, seed, scenario, SUMO version, pre-branch policy, models with checksums,
//                      per-scene status

#include "iaplan/experiment/app_config.hpp"
#include "iaplan/predict/evaluation.hpp"

#include <string>
#include <vector>

namespace iaplan::experiment {

struct CounterfactualOptions {
  std::string out_dir;
  int scenes = 1;
  int jobs = 1;
  bool overwrite = false;
  bool resume = false;  ///< continue the run in out_dir: keep the scenes already scored (iaplan/runs/resume.hpp)
  bool progress = true;
  double branch_delay_s = 0.0;             ///< branching instant = the ego's lane-change request + this
  std::vector<predict::ModelSpec> models;  ///< besides the constant-velocity baseline `cv`
};

struct CounterfactualSummary {
  int ok = 0;      ///< scenes scored
  int failed = 0;  ///< scenes that failed (reasons in the manifest)
  double wall_s = 0.0;
  std::string summary_markdown;
  int stop_signal = 0;  ///< the SIGINT/SIGTERM that interrupted the run (no tables written), else 0
  int finished = 0;     ///< scenes scored when it was interrupted
};

/// Runs the scenes 0 … scenes − 1 and writes DIR (see the file comment). Throws InputError for a config that
/// is not av_hdv with a plant-driven AV, a model name given twice or reserved (`cv`), unusable model files
/// (named), and an existing DIR without `overwrite` or `resume` (or, with `resume`, a DIR of another run,
/// naming the differing keys). On SIGINT/SIGTERM the workers stop, the scored scenes stay recorded and the
/// summary says so (stop_signal).
CounterfactualSummary run_counterfactual(const AppConfig& config, const CounterfactualOptions& options);

}  // namespace iaplan::experiment
