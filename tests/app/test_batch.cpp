// The batch engine on its own, with episodes that are plain functions (no SUMO, no model): the manifest from
// the parts in episode order, lost workers named, shards, a resumed run keeping what is complete and redoing
// what is not, and a second fresh run refused.
#include "app/cli_helpers.hpp"
#include "iaplan/common/error.hpp"
#include "iaplan/common/files.hpp"
#include "iaplan/runs/batch.hpp"
#include "iaplan/runs/resume.hpp"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>
#include <unistd.h>
#include <vector>

namespace fs = std::filesystem;
namespace data = iaplan::data;
namespace runs = iaplan::runs;
using iaplan::test::ScratchDir;

namespace {

data::RunInfo test_info(int episodes) {
  data::RunInfo info;
  info.command = "generate";
  info.config_hash = "0123";
  info.scenario = "none.sumocfg";
  info.mode = "hdv_hdv";
  info.seed = 5;
  info.episodes_requested = episodes;
  return info;
}

/// Episode `index`: writes its log "episode <index>" and its part; odd indices fail, index 4 kills its worker.
bool test_episode(const fs::path& out, int index, std::vector<int>* ran = nullptr) {
  if (index == 4) {
    ::_exit(3);
  }
  if (ran != nullptr) {
    ran->push_back(index);
  }
  data::EpisodeEntry e;
  e.index = index;
  e.name = runs::episode_name(index);
  e.status = index % 2 == 0 ? "ok" : "failed";
  e.reason = index % 2 == 0 ? "" : "odd";
  const std::string log = "episode " + std::to_string(index) + "\n";
  e.checksum = iaplan::fnv1a_hex(log);
  e.summary = {{"twice", 2 * index}};
  iaplan::write_file_atomic(data::episode_csv_path(out, e.name), log);
  runs::write_part(out, e);
  return e.status == "ok";
}

data::Manifest read_manifest(const fs::path& out) { return data::Manifest::read(out); }

}  // namespace

TEST(Batch, ManifestListsEveryEpisodeInOrderAndNamesLostWorkers) {
  ScratchDir dir;
  const fs::path out = dir / std::string("run");
  runs::BatchOptions options;
  options.out_dir = out.string();
  options.episodes = 6;
  options.jobs = 2;
  options.progress = false;
  bool ready = false;
  runs::BatchWork work;
  work.on_ready = [&](const fs::path& o) { ready = fs::exists(o / "progress.json"); };
  work.run_episode = [&](int index) { return test_episode(out, index); };
  const runs::BatchSummary s = runs::run_batch(test_info(6), options, work);
  EXPECT_TRUE(ready);
  EXPECT_EQ(s.ok, 2);      // 0 and 2 (4 died)
  EXPECT_EQ(s.failed, 4);  // 1, 3, 5 and the lost 4
  EXPECT_EQ(s.total, 6);
  const data::Manifest m = read_manifest(out);
  ASSERT_EQ(m.episodes.size(), 6u);
  for (int i = 0; i < 6; ++i) {
    const data::EpisodeEntry& e = m.episodes[static_cast<std::size_t>(i)];
    EXPECT_EQ(e.index, i);
    EXPECT_EQ(e.name, runs::episode_name(i));
    if (i == 4) {
      EXPECT_EQ(e.status, "failed");
      EXPECT_NE(e.reason.find("exited with code 3"), std::string::npos) << e.reason;
    } else {
      EXPECT_EQ(e.status, i % 2 == 0 ? "ok" : "failed") << i;
      EXPECT_EQ(e.summary.at("twice").get<int>(), 2 * i);
      EXPECT_EQ(e.checksum, iaplan::fnv1a_hex("episode " + std::to_string(i) + "\n"));
    }
  }
  EXPECT_FALSE(fs::exists(out / ".parts"));
  EXPECT_FALSE(runs::has_progress(out));
  // A second fresh run into the finished directory is refused, naming it.
  try {
    runs::run_batch(test_info(6), options, work);
    ADD_FAILURE() << "a finished run was overwritten without --overwrite";
  } catch (const iaplan::InputError& e) {
    EXPECT_NE(std::string(e.what()).find(out.string()), std::string::npos) << e.what();
  }
}

TEST(Batch, ShardsPartitionTheEpisodesAndOnlyEpisodeRunsOne) {
  EXPECT_EQ(runs::shard_indices(7, 2, 3), (std::vector<int>{1, 4}));
  EXPECT_EQ(runs::shard_indices(7, 3, 3), (std::vector<int>{2, 5}));
  EXPECT_EQ(runs::shard_indices(3, 0, 0), (std::vector<int>{0, 1, 2}));
  runs::BatchOptions options;
  options.episodes = 9;
  options.only_episode = 7;
  EXPECT_EQ(runs::batch_indices(options), (std::vector<int>{7}));
  int index = 0;
  int count = 0;
  runs::parse_shard("2/8", index, count);
  EXPECT_EQ(index, 2);
  EXPECT_EQ(count, 8);
  for (const char* bad : {"0/3", "4/3", "2", "a/b", "1/0"}) {
    EXPECT_THROW(runs::parse_shard(bad, index, count), iaplan::InputError) << bad;
  }
}

TEST(Batch, ResumeKeepsCompleteEpisodesAndRedoesTheRest) {
  ScratchDir dir;
  const fs::path out = dir / std::string("run");
  runs::BatchOptions options;
  options.out_dir = out.string();
  options.episodes = 4;
  options.jobs = 1;
  options.progress = false;
  // An interrupted run: episodes 0 and 2 finished, then episode 2's log was damaged.
  runs::prepare_run_dir(out, runs::run_identity(test_info(4)), {0, 1, 2, 3}, false, false);
  test_episode(out, 0);
  test_episode(out, 2);
  iaplan::write_file_atomic(data::episode_csv_path(out, runs::episode_name(2)), "damaged\n");
  options.resume = true;
  std::vector<int> ran;
  runs::BatchWork work;
  work.run_episode = [&](int index) { return test_episode(out, index, &ran); };
  const runs::BatchSummary s = runs::run_batch(test_info(4), options, work);
  EXPECT_EQ(ran, (std::vector<int>{1, 2, 3}));
  EXPECT_EQ(s.kept, 1);
  EXPECT_EQ(s.ok, 2);
  EXPECT_EQ(s.failed, 2);
  const data::Manifest m = read_manifest(out);
  ASSERT_EQ(m.episodes.size(), 4u);
  EXPECT_EQ(m.episodes[2].checksum, iaplan::fnv1a_hex("episode 2\n"));
  // Resuming with another run's identity is refused.
  options.overwrite = false;
  const fs::path out2 = dir / std::string("run2");
  runs::prepare_run_dir(out2, runs::run_identity(test_info(4)), {0, 1, 2, 3}, false, false);
  options.out_dir = out2.string();
  data::RunInfo other = test_info(4);
  other.seed = 6;
  EXPECT_THROW(runs::run_batch(other, options, work), iaplan::InputError);
}
