#pragma once
// Reader and writer of the on-disk predictor dataset (docs/dataset_format.md: DIR/meta.json +
// DIR/samples.f32), conversions between a record and the planner-facing PredictionScene, the split by
// episode, and a synthetic two-vehicle generator for tests and benchmarks.

#include "iaplan/common/prediction.hpp"
#include "iaplan/data/record.hpp"

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace iaplan::predict {

/// The record layout and writer are the data stage's (one definition of the on-disk format).
namespace layout = data::layout;
using data::write_record;

struct DatasetEpisode {
  std::string name;
  std::int64_t first_sample = 0;
  std::int64_t samples = 0;
  std::string kind;  ///< "hdv_hdv" or "av_hdv"
  /// Episodes of one group are never split apart (e.g. one NGSIM vehicle's episodes); the episode's name when
  /// meta.json gives none.
  std::string group;
};

/// A whole dataset in memory: `records` holds samples() × layout::kRecordFloats floats.
struct Dataset {
  std::vector<DatasetEpisode> episodes;
  std::vector<float> records;
  std::string source;  ///< directory it was read from (for messages)

  std::int64_t samples() const { return static_cast<std::int64_t>(records.size()) / layout::kRecordFloats; }
  const float* record(std::int64_t i) const { return records.data() + i * layout::kRecordFloats; }
};

/// Reads DIR/meta.json and DIR/samples.f32, checking the format name, version, sampling (16/25/0.2 s/24),
/// record size, field offsets, the file size and the episode ranges. Throws InputError naming the file
/// and the problem.
Dataset read_dataset(const std::filesystem::path& dir);

/// The same from memory: the text of meta.json and the bytes of samples.f32 (`meta_name`, `samples_name`
/// stand for the files in messages). Every meta.json key is type- and range-checked with its name in the
/// message, sizes are compared without overflow, and a NaN or infinity is reported with its record, episode
/// and field (e.g. "record 3 (episode 'ep000001'), field target_future[12][1]: non-finite value nan").
Dataset parse_dataset(const std::string& meta_text, const std::string& samples_bytes, const std::string& meta_name,
                      const std::string& samples_name);

/// Writes `data` as DIR/meta.json + DIR/samples.f32 (each atomically). `created_by` goes into meta.json.
void write_dataset(const std::filesystem::path& dir, const Dataset& data, const std::string& created_by);

/// The episodes with the given indices (in that order), records renumbered contiguously.
Dataset select_episodes(const Dataset& data, const std::vector<int>& episode_indices);

/// Episode indices split into (train, validation) by a seeded shuffle of the `episodes` list.
/// At least one episode goes to each side when there are two or more.
struct EpisodeSplit {
  std::vector<int> train;
  std::vector<int> validation;
};
EpisodeSplit split_episodes(int episode_count, double validation_fraction, std::uint64_t seed);
/// The same split over the dataset's episode groups (in order of first appearance): all episodes of a group
/// go to the same side. With one episode per group it equals split_episodes(episodes, fraction, seed).
EpisodeSplit split_episode_groups(const Dataset& data, double validation_fraction, std::uint64_t seed);

/// FNV-1a checksum (16 hex digits) of the records and the episode list (names, sizes, groups): two datasets
/// with equal checksums hold the same samples in the same order.
std::string dataset_checksum(const Dataset& data);

/// The observation of record `i` as the planner would hand it to a predictor.
PredictionScene scene_of(const Dataset& data, std::int64_t i);
/// The ego's future of record `i` (the AV plan input).
PlanPath ego_future_of(const Dataset& data, std::int64_t i);
/// The target HDV's actual future of record `i` (the prediction target).
PredictedPath target_future_of(const Dataset& data, std::int64_t i);
/// Parameters of the synthetic two-vehicle generator.
struct SyntheticOptions {
  int episodes = 10;
  double duration_s = 16.0;  ///< episode length; windows need 3 s of history and 5 s of future
  std::uint64_t seed = 1;
  int window_stride = 1;  ///< windows every stride × 0.2 s
  double lane_width_m = 3.5;
  int lanes = 3;
  double speed_limit_mps = 30.0;
  /// The target's response to the ego: "hdv_hdv" (teacher data) or "av_hdv", where the target keeps a
  /// longer time gap, reacts more softly and waits for a larger gap before merging (the premise of the
  /// transfer stage: HDVs respond to an AV differently). Also the episodes' `kind`.
  std::string kind = "hdv_hdv";
  /// The target also has a leader in its own lane (recorded as neighbour slot 0, the slot select_neighbours
  /// gives it): a third vehicle with its own piecewise-constant acceleration, which the target follows with a
  /// 1 s reaction time until it merges (not before 5–10 s). The target's future then depends on a vehicle the
  /// pairwise model does not see (the scene encoder's known answer, tests/predict/test_training.cpp).
  bool target_leader = false;
  /// With target_leader: the target's reaction time to its leader [s], in [0, 2], rounded to 0.2 s steps. At
  /// 0 the target's own history reveals its leader (its acceleration is a function of the leader's state now).
  double leader_reaction_s = 1.0;
};

/// Two vehicles on a straight multi-lane road at 5 Hz. The ego changes its acceleration at random times
/// (unpredictable from its history); the target HDV follows the ego's lane-centre at a desired gap with a
/// linear car-following law and changes lane towards the ego's lane when the ego gets ahead of it, so the
/// target's future depends on the ego's future: an interaction-aware model can learn what a history-only
/// model cannot. With `target_leader`, it also answers its own leader until it merges. Deterministic for
/// `options.seed`. Throws InputError for an unknown `kind` or a reaction time out of range.
Dataset make_synthetic_dataset(const SyntheticOptions& options);

}  // namespace iaplan::predict
