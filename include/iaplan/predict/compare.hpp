#pragma once
// `iaplan compare-predictors` (the paper's Figs. 9 and 11 with seeds and data sizes): student-data subsamples,
// the per-model scores behind the comparison table, and the table itself (table.md, table.json). The
// orchestration (training processes, resume, manifest) is the CLI's (src/app/cmd_compare_predictors.cpp).

#include "iaplan/predict/dataset.hpp"

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace iaplan::predict {

/// One size of the student data: a fraction of the teacher set's sample count, or "all" of the student set.
struct StudentSize {
  std::string label;                   ///< as given: "0.05" or "all"
  double fraction = 0.0;               ///< of the teacher set's samples (0 for "all")
  std::int64_t requested_samples = 0;  ///< round(fraction × teacher samples); the student set's size for "all"
  std::int64_t samples = 0;            ///< in the subsample
  int episodes = 0;                    ///< in the subsample
  bool capped = false;                 ///< more was requested than the student set holds: all of it is used
};

/// Parses "0.01,0.05,0.2" or "all" (comma-separated, each a fraction > 0 or "all", no duplicates). Throws
/// InputError naming `option` and the bad entry.
std::vector<std::string> parse_student_sizes(const std::string& list, const std::string& option);

/// The student data of one size: the episodes in the order of a seeded shuffle (mt19937_64(seed), our own
/// Fisher–Yates), taken until they hold at least `requested_samples` (at least two episodes, so the 90/10
/// split is possible), in their original order. Smaller sizes are prefixes of larger ones (nested subsets).
/// `size` gets the counts and the capped flag.
Dataset subsample_episodes(const Dataset& student, std::uint64_t seed, StudentSize& size);

/// One model of the comparison (or a kinematic baseline).
struct ComparedModel {
  std::string network;         ///< teacher, student, hai, ctf, finetune, cv, ca
  std::string size;            ///< StudentSize::label; empty for teacher, cv, ca (independent of the size)
  int seed = 0;                ///< training seed; 0 for cv, ca and a given teacher
  std::filesystem::path file;  ///< model file; empty for cv, ca
};

/// Per-model scores: every scorer adds columns to table.md / table.json (mean and spread over seeds like the
/// test-set metrics): the test-set metrics, and with `--counterfactual` the branch scores of DESIGN.md §12;
/// cmd_compare_predictors.cpp assembles the list.
class ModelScorer {
 public:
  virtual ~ModelScorer() = default;
  /// Column keys this scorer produces, in display order (units in the names, e.g. "ade_m").
  virtual std::vector<std::string> columns() const = 0;
  /// Scores one model. A column missing from the result is shown as "–" (e.g. a score that does not apply
  /// to the kinematic baselines). Throws on a model that cannot be scored.
  virtual std::map<std::string, double> score(const ComparedModel& model) const = 0;
};

/// The test-set metrics (docs/predictor.md, Evaluation): ade_m, fde_m, ade_{1..5}s_m, fde_{1..5}s_m,
/// rmse_{1..5}s_m, all on every sample of `test` (each record's ego future as the plan input); cv and ca are
/// the constant-velocity and constant-acceleration baselines.
class TestSetScorer final : public ModelScorer {
 public:
  explicit TestSetScorer(const Dataset& test) : test_(test) {}
  std::vector<std::string> columns() const override;
  std::map<std::string, double> score(const ComparedModel& model) const override;

 private:
  const Dataset& test_;
};

/// Scores on the branches of an `iaplan counterfactual` run (its `branches/` data set: one episode per scene,
/// the motion actually driven first, then every candidate plan SUMO completed, each record's ego future the
/// plan and its target future SUMO's response to it). Columns:
///   cf_ade_m, cf_fde_m     mean over the candidate branches (not the driven one);
///   cf_sensitivity_r       Pearson r, over every pair of candidates of a scene, between the predicted and the
///                          true mean distance of the target's responses to the two plans;
///   cf_sensitivity_slope   least-squares slope of predicted on true difference (1: the right magnitude).
/// The sensitivity columns are missing for a predictor whose answer does not depend on the plan (largest
/// predicted difference below 1 mm: cv, ca, a no-plan model). Throws InputError for a data set that has no
/// candidate branches.
/// Predicted differences between the answers to two plans below this are float rounding of a prediction that
/// does not depend on the plan (a no-plan model's are ~1e-5 m), not plan sensitivity [m]. Shared by the
/// counterfactual run's own tables and CounterfactualScorer.
inline constexpr double kNoPlanSensitivity_m = 1e-3;

class CounterfactualScorer final : public ModelScorer {
 public:
  explicit CounterfactualScorer(const Dataset& branches);
  std::vector<std::string> columns() const override;
  std::map<std::string, double> score(const ComparedModel& model) const override;

 private:
  const Dataset& branches_;
};

/// A scored model.
struct ModelScores {
  ComparedModel model;
  std::map<std::string, double> scores;
};

/// The comparison's results, as written to table.md and table.json.
struct CompareTable {
  std::vector<StudentSize> sizes;
  std::vector<std::string> networks;          ///< display order: teacher first, then the trained students, cv, ca
  std::map<std::string, std::string> labels;  ///< network → display name (default: the network's own name)
  std::vector<std::string> columns;           ///< every scorer's columns, in order
  std::vector<ModelScores> models;
  std::string test_source;
  std::int64_t test_samples = 0;
};

/// Scores every model with every scorer (in order), in the order given.
std::vector<ModelScores> score_models(const std::vector<ComparedModel>& models,
                                      const std::vector<const ModelScorer*>& scorers);

/// Mean, sample standard deviation (0 for one value), minimum and maximum of a column over the seeds of one
/// network and size.
struct Spread {
  int count = 0;
  double mean = 0.0;
  double std = 0.0;
  double min = 0.0;
  double max = 0.0;
};
/// The spread of `column` over the models of `network` at `size` (size-independent networks — teacher,
/// cv, ca — match every size). count 0 if none has the column.
Spread spread_of(const CompareTable& table, const std::string& network, const std::string& size,
                 const std::string& column);

/// The paper's reported reductions of the student's ADE/FDE [%] (driver-simulator and Waymo data sets).
struct PaperReduction {
  std::string versus;  ///< teacher, hai, ctf
  double simulator_ade_percent;
  double simulator_fde_percent;
  double waymo_ade_percent;
  double waymo_fde_percent;
};
const std::vector<PaperReduction>& paper_reductions();

/// table.md: per size, mean ± std (min–max) over seeds of every column shown, then the relative reductions
/// of the student beside the paper's.
std::string compare_table_markdown(const CompareTable& table);
/// table.json: sizes, every model's scores, the spreads per network and size, and the reductions.
std::string compare_table_json(const CompareTable& table);

}  // namespace iaplan::predict
