#include "iaplan/common/error.hpp"
#include "iaplan/common/files.hpp"
#include "iaplan/predict/dataset.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <set>

namespace fs = std::filesystem;
using namespace iaplan;
using namespace iaplan::predict;

namespace {

fs::path temp_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("iaplan_test_dataset_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  return dir;
}

std::string error_of(const fs::path& dir) {
  try {
    read_dataset(dir);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Dataset, SyntheticWriteReadRoundTrip) {
  SyntheticOptions opt;
  opt.episodes = 3;
  const Dataset data = make_synthetic_dataset(opt);
  ASSERT_EQ(data.episodes.size(), 3u);
  ASSERT_GT(data.samples(), 30);
  const fs::path dir = temp_dir("roundtrip");
  write_dataset(dir, data, "test");
  const Dataset back = read_dataset(dir);
  EXPECT_EQ(back.records, data.records);
  ASSERT_EQ(back.episodes.size(), data.episodes.size());
  EXPECT_EQ(back.episodes[2].first_sample, data.episodes[2].first_sample);
  EXPECT_EQ(back.episodes[1].name, "syn000001");
  const auto meta = nlohmann::json::parse(read_file(dir / "meta.json"));
  EXPECT_EQ(meta["version"], 2);
  EXPECT_EQ(meta["record_floats"], 1072);
  EXPECT_EQ(meta["max_neighbours"], 8);
  EXPECT_EQ(meta["fields"][6]["name"], "road");
  EXPECT_EQ(meta["fields"][6]["offset"], 260);
  EXPECT_EQ(meta["fields"][9]["name"], "neighbour_history");
  EXPECT_EQ(meta["fields"][9]["offset"], 432);
  EXPECT_EQ(meta["fields"][10]["name"], "neighbour_valid");
  EXPECT_EQ(meta["fields"][10]["offset"], 944);
  fs::remove_all(dir);
}

TEST(Dataset, NeighboursRoundTripThroughTheRecord) {
  const Dataset data = make_synthetic_dataset(SyntheticOptions{});
  PredictionScene scene = scene_of(data, 3);
  scene.neighbours[2].history[15] = {12.5, 3.5, 29.0, -0.25};
  scene.neighbours[2].valid[15] = true;
  scene.neighbours[2].history[3] = {99.0, 99.0, 99.0, 99.0};  // not observed: written as zeros
  std::vector<float> record(layout::kRecordFloats);
  write_record(scene, ego_future_of(data, 3), target_future_of(data, 3), {0, 0, 0, 0}, record.data());
  Dataset one;
  one.records = record;
  one.episodes.push_back({"e", 0, 1, "av_hdv", "e"});
  const PredictionScene back = scene_of(one, 0);
  EXPECT_TRUE(back.neighbours[2].present());
  EXPECT_FALSE(back.neighbours[1].present());
  EXPECT_FLOAT_EQ(back.neighbours[2].history[15].s_m, 12.5f);
  EXPECT_FLOAT_EQ(back.neighbours[2].history[15].vd_mps, -0.25f);
  EXPECT_FALSE(back.neighbours[2].valid[3]);
  EXPECT_EQ(back.neighbours[2].history[3].s_m, 0.0);
  EXPECT_EQ(record[layout::kNeighbourValid + 2 * kHistoryPoints + 15], 1.0f);
}

// A data set written before the scene encoder (format version 1, 432 floats a record) is still read: every
// field as written, the neighbour slots empty.
TEST(Dataset, VersionOneDataSetsAreReadWithEmptyNeighbourSlots) {
  SyntheticOptions options;
  options.episodes = 2;
  const Dataset data = make_synthetic_dataset(options);
  nlohmann::json fields = nlohmann::json::array();
  for (const auto& f : layout::fields_v1())
    fields.push_back({{"name", f.name}, {"shape", f.shape}, {"offset", f.offset}});
  nlohmann::json episodes = nlohmann::json::array();
  for (const auto& e : data.episodes) {
    episodes.push_back({{"name", e.name}, {"first_sample", e.first_sample}, {"samples", e.samples}, {"kind", e.kind}});
  }
  const nlohmann::json meta = {{"format", "iaplan-dataset"}, {"version", 1},     {"history_points", 16},
                               {"horizon_points", 25},       {"step_s", 0.2},    {"road_points", 24},
                               {"record_floats", 432},       {"fields", fields}, {"samples", data.samples()},
                               {"episodes", episodes}};
  std::string bytes;
  for (std::int64_t i = 0; i < data.samples(); ++i) {
    bytes.append(reinterpret_cast<const char*>(data.record(i)), 432 * sizeof(float));
  }
  const Dataset back = parse_dataset(meta.dump(), bytes, "v1/meta.json", "v1/samples.f32");
  ASSERT_EQ(back.samples(), data.samples());
  EXPECT_EQ(back.records, data.records);  // the synthetic records have no neighbours either
  // A version-1 file with the new record size is refused, naming the key.
  nlohmann::json wrong = meta;
  wrong["record_floats"] = 1072;
  try {
    parse_dataset(wrong.dump(), bytes, "v1/meta.json", "v1/samples.f32");
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'record_floats'"), std::string::npos) << e.what();
  }
  nlohmann::json future = meta;
  future["version"] = 3;
  try {
    parse_dataset(future.dump(), bytes, "v1/meta.json", "v1/samples.f32");
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("unsupported version 3 (this build reads 1 and 2; rebuild the data set"),
              std::string::npos)
        << e.what();
  }
}

TEST(Dataset, SyntheticTargetLeaderIsNeighbourSlotZeroAheadInTheTargetsLane) {
  SyntheticOptions opt;
  opt.episodes = 4;
  const Dataset plain = make_synthetic_dataset(opt);
  opt.target_leader = true;
  const Dataset led = make_synthetic_dataset(opt);
  EXPECT_EQ(led.records, make_synthetic_dataset(opt).records);  // deterministic
  EXPECT_EQ(led.samples(), plain.samples());
  int present = 0, ahead_in_lane = 0;
  for (std::int64_t i = 0; i < led.samples(); ++i) {
    const PredictionScene sp = scene_of(plain, i), sl = scene_of(led, i);
    for (const auto& nb : sp.neighbours) EXPECT_FALSE(nb.present());  // no neighbours without the option
    for (int n = 1; n < kMaxNeighbours; ++n) EXPECT_FALSE(sl.neighbours[n].present());
    if (!sl.neighbours[0].present()) continue;
    ++present;
    const RoadState& leader = sl.neighbours[0].history[kHistoryPoints - 1];
    const RoadState& target = sl.hdv_history[kHistoryPoints - 1];
    EXPECT_LE(std::abs(leader.s_m - target.s_m), kNeighbourRange_m);
    // Before the target's merge (it has not left its lane centre) the leader is ahead of it in that lane.
    if (std::abs(target.d_m - leader.d_m) < 0.01 && std::abs(target.vd_mps) < 1e-6) {
      ++ahead_in_lane;
      EXPECT_GT(leader.s_m, target.s_m) << "record " << i;
    }
  }
  EXPECT_GT(present, led.samples() / 2);
  EXPECT_GT(ahead_in_lane, led.samples() / 5);
  opt.leader_reaction_s = 0.0;  // an instant answer: the same leader, another target track
  EXPECT_NE(make_synthetic_dataset(opt).records, led.records);
  opt.leader_reaction_s = 2.5;
  try {
    make_synthetic_dataset(opt);
    ADD_FAILURE() << "no error for a 2.5 s reaction time";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("leader reaction time 2.5 s is not in [0, 2] s"), std::string::npos)
        << e.what();
  }
}

TEST(Dataset, SyntheticIsDeterministicAndSeedDependent) {
  SyntheticOptions opt;
  opt.episodes = 2;
  const auto a = make_synthetic_dataset(opt);
  const auto b = make_synthetic_dataset(opt);
  opt.seed = 2;
  const auto c = make_synthetic_dataset(opt);
  EXPECT_EQ(a.records, b.records);
  EXPECT_NE(a.records, c.records);
  opt.seed = 1;
  opt.kind = "av_hdv";
  const auto d = make_synthetic_dataset(opt);
  EXPECT_EQ(d.episodes[0].kind, "av_hdv");
  EXPECT_EQ(d.samples(), a.samples());
  EXPECT_NE(d.records, a.records);  // same ego motion, different response
  opt.kind = "bg";
  EXPECT_THROW(make_synthetic_dataset(opt), InputError);
}

TEST(Dataset, SyntheticWindowsArePhysicallyConsistent) {
  SyntheticOptions opt;
  opt.episodes = 2;
  const Dataset data = make_synthetic_dataset(opt);
  for (std::int64_t i = 0; i < data.samples(); ++i) {
    const PredictionScene scene = scene_of(data, i);
    // Ego at the origin of the predictor frame "now".
    EXPECT_NEAR(scene.av_history[kHistoryPoints - 1].s_m, 0.0, 1e-4);
    // First future step of the target is near now + v·0.2 s.
    const auto& now = scene.hdv_history[kHistoryPoints - 1];
    const PredictedPath future = target_future_of(data, i);
    EXPECT_NEAR(future[0].s_m, now.s_m + now.vs_mps * kPredictorStep_s, 0.2);
  }
  // The first windows have a partially unobserved history (steps before the episode start).
  const PredictionScene first = scene_of(data, 0);
  EXPECT_FALSE(first.av_history_valid[0]);
  EXPECT_TRUE(first.av_history_valid[kHistoryPoints - 1]);
}

TEST(Dataset, RecordRoundTripThroughScene) {
  SyntheticOptions opt;
  opt.episodes = 1;
  const Dataset data = make_synthetic_dataset(opt);
  std::vector<float> record(layout::kRecordFloats);
  const float* original = data.record(7);
  write_record(
      scene_of(data, 7), ego_future_of(data, 7), target_future_of(data, 7),
      {original[layout::kMeta], original[layout::kMeta + 1], original[layout::kMeta + 2], original[layout::kMeta + 3]},
      record.data());
  for (int i = 0; i < layout::kRecordFloats; ++i) EXPECT_EQ(record[i], original[i]) << "float " << i;
}

TEST(Dataset, ReaderNamesTheProblem) {
  SyntheticOptions opt;
  opt.episodes = 2;
  const Dataset data = make_synthetic_dataset(opt);
  const fs::path dir = temp_dir("errors");
  write_dataset(dir, data, "test");
  const std::string meta_text = read_file(dir / "meta.json");
  auto meta = nlohmann::json::parse(meta_text);

  EXPECT_NE(error_of(dir / "nope").find("does not exist"), std::string::npos);

  meta["record_floats"] = 400;
  write_file_atomic(dir / "meta.json", meta.dump());
  std::string msg = error_of(dir);
  EXPECT_NE(msg.find("meta.json"), std::string::npos) << msg;
  EXPECT_NE(msg.find("record_floats"), std::string::npos) << msg;

  meta = nlohmann::json::parse(meta_text);
  meta["fields"][5]["offset"] = 211;
  write_file_atomic(dir / "meta.json", meta.dump());
  msg = error_of(dir);
  EXPECT_NE(msg.find("field 'target_future'"), std::string::npos) << msg;

  meta = nlohmann::json::parse(meta_text);
  meta["episodes"][1]["first_sample"] = 3;
  write_file_atomic(dir / "meta.json", meta.dump());
  msg = error_of(dir);
  EXPECT_NE(msg.find("contiguous"), std::string::npos) << msg;

  write_file_atomic(dir / "meta.json", meta_text);
  const std::string samples = read_file(dir / "samples.f32");
  write_file_atomic(dir / "samples.f32", samples.substr(0, samples.size() - 4));
  msg = error_of(dir);
  EXPECT_NE(msg.find("samples.f32"), std::string::npos) << msg;
  EXPECT_NE(msg.find("expected"), std::string::npos) << msg;

  write_file_atomic(dir / "meta.json", "{ not json");
  msg = error_of(dir);
  EXPECT_NE(msg.find("not valid JSON"), std::string::npos) << msg;
  fs::remove_all(dir);
}

TEST(Dataset, FromMemoryEveryKeyAndSizeIsChecked) {
  SyntheticOptions opt;
  opt.episodes = 2;
  opt.duration_s = 9.0;
  const Dataset data = make_synthetic_dataset(opt);
  const fs::path dir = temp_dir("memory");
  write_dataset(dir, data, "test");
  const std::string meta_text = read_file(dir / "meta.json");
  const std::string samples = read_file(dir / "samples.f32");
  fs::remove_all(dir);
  const auto error = [&](const std::string& meta, const std::string& bytes) -> std::string {
    try {
      parse_dataset(meta, bytes, "ds/meta.json", "ds/samples.f32");
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(parse_dataset(meta_text, samples, "m", "s").records, data.records);

  struct Case {
    const char* pointer;
    nlohmann::json value;
    std::string message;
  };
  const std::int64_t n = data.samples();
  const std::vector<Case> cases = {
      {"/samples", "many", "ds/meta.json: key 'samples': expected an integer in [0, 1099511627776], found \"many\""},
      {"/samples", 1e300, "ds/meta.json: key 'samples': expected an integer in [0, 1099511627776], found 1e+300"},
      {"/version", 1.5, "ds/meta.json: key 'version': expected an integer >= 0, found 1.5"},
      {"/step_s", "0.2", "ds/meta.json: key 'step_s': expected a finite number, found \"0.2\""},
      {"/episodes/1/samples", -1, "ds/meta.json: episodes[1]: key 'samples': expected an integer in [0, "},
      {"/episodes/0/name", 5, "ds/meta.json: episodes[0]: key 'name': expected a string, found 5"},
      {"/episodes/1/first_sample", 3, "episodes[1] ('syn000001') starts at sample 3, expected "},
      {"/fields/2/offset", "x", "field 'ego_history_valid': key 'offset': expected an integer in [0, 1072]"},
      {"/episodes", nlohmann::json::object(), "ds/meta.json: key 'episodes': expected an array, found {}"},
  };
  for (const auto& c : cases) {
    auto meta = nlohmann::json::parse(meta_text);
    meta[nlohmann::json::json_pointer(c.pointer)] = c.value;
    const std::string msg = error(meta.dump(), samples);
    EXPECT_NE(msg.find(c.message), std::string::npos) << c.pointer << "\n" << msg;
  }
  // 2^62 samples in one episode: 2^62 × 1728 bytes wraps to 0 in 64 bits, so an empty samples.f32 would
  // have passed a multiplied size check and asked for 2^62 × 432 floats.
  auto meta = nlohmann::json::parse(meta_text);
  meta["samples"] = std::int64_t{1} << 62;
  meta["episodes"] = nlohmann::json::array({{{"name", "e"}, {"first_sample", 0}, {"samples", std::int64_t{1} << 62}}});
  EXPECT_NE(error(meta.dump(), "").find("key 'samples': expected an integer in [0, 1099511627776]"), std::string::npos);
  meta["samples"] = n + 1;
  meta["episodes"][0]["samples"] = n + 1;
  EXPECT_NE(error(meta.dump(), samples).find("ds/samples.f32: size " + std::to_string(samples.size()) + " bytes"),
            std::string::npos);

  // A NaN is named by record, episode and field.
  std::string bad = samples;
  const std::size_t record = static_cast<std::size_t>(data.episodes[1].first_sample);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(bad.data() + (record * layout::kRecordFloats + layout::kTargetFuture + 2 * 12 + 1) * sizeof(float), &nan,
              sizeof nan);
  const std::string msg = error(meta_text, bad);
  EXPECT_NE(msg.find("ds/samples.f32: record " + std::to_string(record) +
                     " (episode 'syn000001'), field target_future[12][1]: non-finite value"),
            std::string::npos)
      << msg;
}

TEST(Dataset, SplitByEpisodeIsSeededDisjointAndComplete) {
  const auto a = split_episodes(10, 0.2, 5);
  const auto b = split_episodes(10, 0.2, 5);
  EXPECT_EQ(a.train, b.train);
  EXPECT_EQ(a.validation, b.validation);
  EXPECT_EQ(a.validation.size(), 2u);
  EXPECT_EQ(a.train.size(), 8u);
  std::set<int> all(a.train.begin(), a.train.end());
  all.insert(a.validation.begin(), a.validation.end());
  EXPECT_EQ(all.size(), 10u);
  bool any_different = false;
  for (std::uint64_t seed = 6; seed < 12; ++seed)
    any_different |= split_episodes(10, 0.2, seed).validation != a.validation;
  EXPECT_TRUE(any_different);
  EXPECT_EQ(split_episodes(2, 0.2, 1).validation.size(), 1u);
}

TEST(Dataset, SelectEpisodesRenumbers) {
  SyntheticOptions opt;
  opt.episodes = 3;
  const Dataset data = make_synthetic_dataset(opt);
  const Dataset sub = select_episodes(data, {2, 0});
  ASSERT_EQ(sub.episodes.size(), 2u);
  EXPECT_EQ(sub.episodes[0].name, "syn000002");
  EXPECT_EQ(sub.episodes[0].first_sample, 0);
  EXPECT_EQ(sub.episodes[1].first_sample, data.episodes[2].samples);
  EXPECT_EQ(sub.record(0)[0], data.record(data.episodes[2].first_sample)[0]);
}
