// The command line as users script it: real SUMO, small batches.
#include "app/cli_helpers.hpp"

#include <nlohmann/json.hpp>

using namespace iaplan::test;

namespace {

const std::string kConfig = std::string(IAPLAN_CONFIG_DIR) + "/default.yaml";
// The batch machinery's tests drive the AV with the scripted policy (fast, and free of the MPC's wall-clock
// deadline); the pipeline has its own tests.
const std::string kScripted = " --policy scripted";
const std::string kHdvConfig = std::string(IAPLAN_CONFIG_DIR) + "/hdv_dataset.yaml";

std::string generate(const std::string& config, int episodes, const std::string& out, const std::string& extra = "") {
  return "generate --config " + config + " --episodes " + std::to_string(episodes) + " --out " + out + " --quiet " +
         extra;
}

nlohmann::json manifest(const std::string& dir) { return nlohmann::json::parse(slurp(dir + "/manifest.json")); }

}  // namespace

TEST(Cli, SimulateWritesEpisodeLogAndManifest) {
  ScratchDir dir;
  const auto r = run_iaplan("simulate --config " + kConfig + " --out " + dir / "run");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto m = manifest(dir / "run");
  EXPECT_EQ(m["episodes"].size(), 1u);
  EXPECT_EQ(m["episodes"][0]["status"], "ok");
  EXPECT_EQ(m["sumo_version"], "1.15.0");
  const std::string csv = slurp(dir / "run/episodes/ep000000.csv");
  EXPECT_EQ(csv.rfind("time_s,vehicle_id,role,x_m,y_m,", 0), 0u);
  EXPECT_NE(csv.find(",AV,"), std::string::npos);
  EXPECT_NE(csv.find(",HDV,"), std::string::npos);
  EXPECT_TRUE(std::filesystem::exists(dir / "run/road.json"));
  EXPECT_FALSE(std::filesystem::exists(dir / "run/.parts"));
}

TEST(Cli, SameSeedGivesByteIdenticalRunsAndJobsDoNotMatter) {
  ScratchDir dir;
  ASSERT_EQ(run_iaplan(generate(kHdvConfig, 12, dir / "a", "--jobs 1")).exit_code, 0);
  ASSERT_EQ(run_iaplan(generate(kHdvConfig, 12, dir / "b", "--jobs 1")).exit_code, 0);
  ASSERT_EQ(run_iaplan(generate(kHdvConfig, 12, dir / "c", "--jobs 2")).exit_code, 0);
  const auto a = tree(dir / "a");
  EXPECT_EQ(a.size(), 12u + 2u);
  EXPECT_EQ(a, tree(dir / "b"));
  EXPECT_EQ(a, tree(dir / "c"));
  ASSERT_EQ(run_iaplan(generate(kHdvConfig, 12, dir / "d", "--seed 99")).exit_code, 0);
  EXPECT_NE(a.at("episodes/ep000003.csv"), tree(dir / "d").at("episodes/ep000003.csv"));
}

TEST(Cli, ShardsAreDisjointAndMergeIntoTheUnshardedRun) {
  ScratchDir dir;
  ASSERT_EQ(run_iaplan(generate(kConfig, 10, dir / "full", "--jobs 2" + kScripted)).exit_code, 0);
  std::string shards;
  for (int i = 1; i <= 3; ++i) {
    const std::string out = dir / ("shard" + std::to_string(i));
    ASSERT_EQ(run_iaplan(generate(kConfig, 10, out, "--shard " + std::to_string(i) + "/3" + kScripted)).exit_code, 0);
    shards += " " + out;
  }
  EXPECT_EQ(manifest(dir / "shard1")["episodes"].size(), 4u);  // 0, 3, 6, 9
  EXPECT_EQ(manifest(dir / "shard2")["episodes"].size(), 3u);
  const auto merged = run_iaplan("merge --out " + dir / "merged" + shards);
  ASSERT_EQ(merged.exit_code, 0) << merged.output;
  EXPECT_EQ(tree(dir / "full"), tree(dir / "merged"));

  const auto missing = run_iaplan("merge --out " + dir / "m2" + " " + dir / "shard1" + " " + dir / "shard3");
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.output.find("missing shard(s) 2/3"), std::string::npos) << missing.output;
  const auto twice = run_iaplan("merge --out " + dir / "m3" + " " + dir / "shard1" + " " + dir / "shard1");
  EXPECT_EQ(twice.exit_code, 2);
  EXPECT_NE(twice.output.find("given twice"), std::string::npos) << twice.output;
}

TEST(Cli, BadShardFailsClearly) {
  ScratchDir dir;
  for (const std::string bad : {"0/3", "4/3", "x", "1/0", "2-3"}) {
    const auto r = run_iaplan(generate(kConfig, 4, dir / "o", "--shard " + bad));
    EXPECT_EQ(r.exit_code, 2) << bad;
    EXPECT_NE(r.output.find("--shard '" + bad + "'"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("1 <= i <= N"), std::string::npos) << r.output;
  }
}

TEST(Cli, BadConfigReportsEveryErrorWithFileKeyAndValue) {
  ScratchDir dir;
  const std::string cfg = dir / "bad.yaml";
  write_text(cfg,
             "seed: 3\n"
             "scenario:\n  duration_s: -5\n  sumocfg: " +
                 std::string(IAPLAN_SCENARIO_DIR) +
                 "/highway3/highway_low.sumocfg\n"
                 "encounter:\n  mode: robots\n  gap_m: [10, -10]\n"
                 "driver:\n  sigma: lots\n"
                 "backgrund:\n  vehicles: 3\n");
  const auto r = run_iaplan("simulate --config " + cfg + " --out " + dir / "o");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("5 errors"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(cfg + ":3: key 'scenario.duration_s': value '-5': expected a number in [1, 3600]"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("key 'encounter.mode': value 'robots': expected one of av_hdv, hdv_hdv"), std::string::npos);
  EXPECT_NE(r.output.find("key 'encounter.gap_m'"), std::string::npos);
  EXPECT_NE(r.output.find("key 'driver.sigma': value 'lots'"), std::string::npos);
  EXPECT_NE(r.output.find("key 'backgrund': unknown key"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(dir / "o/manifest.json"));
}

TEST(Cli, MissingScenarioFileIsNamed) {
  ScratchDir dir;
  const std::string cfg = dir / "c.yaml";
  write_text(cfg, "scenario:\n  sumocfg: nowhere/road.sumocfg\n");
  const auto r = run_iaplan("simulate --config " + cfg + " --out " + dir / "o");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("nowhere/road.sumocfg' does not exist"), std::string::npos) << r.output;
}

TEST(Cli, SumoErrorInOneEpisodeIsRecordedAndTheBatchContinues) {
  ScratchDir dir;
  const std::string cfg = dir / "c.yaml";
  // Start positions up to 2.6 km on a 2 km road: some episodes cannot insert their vehicles.
  write_text(cfg, "scenario:\n  sumocfg: " + std::string(IAPLAN_SCENARIO_DIR) +
                      "/highway3/highway_high.sumocfg\n  duration_s: 5\nencounter:\n  start_s_m: [100, 2600]\n");
  const auto r = run_iaplan(generate(cfg, 10, dir / "o", "--jobs 2 --max-failed 10"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto m = manifest(dir / "o");
  int ok = 0;
  int failed = 0;
  for (const auto& e : m["episodes"]) {
    if (e["status"] == "failed") {
      ++failed;
      EXPECT_FALSE(e["reason"].get<std::string>().empty());
    } else {
      ++ok;
    }
  }
  EXPECT_GT(ok, 0);
  EXPECT_GT(failed, 0);
  EXPECT_EQ(m["episodes_failed"], failed);
  // Without the allowance (default 0) the same batch still finishes, but says so in its exit code.
  const auto strict = run_iaplan(generate(cfg, 10, dir / "p", "--jobs 2"));
  EXPECT_EQ(strict.exit_code, 3) << strict.output;
  EXPECT_NE(strict.output.find("more than --max-failed 0"), std::string::npos) << strict.output;
  EXPECT_EQ(manifest(dir / "p")["episodes_failed"], failed);
}

TEST(Cli, ExistingRunIsNotOverwrittenWithoutAsking) {
  ScratchDir dir;
  ASSERT_EQ(run_iaplan("simulate --config " + kConfig + kScripted + " --out " + dir / "o").exit_code, 0);
  const std::string before = slurp(dir / "o/manifest.json");
  const auto again = run_iaplan("simulate --config " + kConfig + kScripted + " --seed 5 --out " + dir / "o");
  EXPECT_EQ(again.exit_code, 2);
  EXPECT_NE(again.output.find("already holds a run"), std::string::npos) << again.output;
  EXPECT_EQ(before, slurp(dir / "o/manifest.json"));
  EXPECT_EQ(
      run_iaplan("simulate --config " + kConfig + kScripted + " --seed 5 --overwrite --out " + dir / "o").exit_code, 0);
}

TEST(Cli, DatasetFromHdvHdvLogsHasDocumentedLayout) {
  ScratchDir dir;
  ASSERT_EQ(run_iaplan(generate(kHdvConfig, 4, dir / "logs")).exit_code, 0);
  const auto r = run_iaplan("dataset --logs " + dir / "logs" + " --out " + dir / "ds");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto meta = nlohmann::json::parse(slurp(dir / "ds/meta.json"));
  EXPECT_EQ(meta["format"], "iaplan-dataset");
  EXPECT_EQ(meta["version"], 2);
  EXPECT_EQ(meta["record_floats"], 1072);
  EXPECT_EQ(meta["episodes"].size(), 4u);
  // 25 s episodes logged at 0.1 ... 25.0 s: windows at t0 = 3.1 ... 19.9 s every 0.2 s = 85 per episode.
  EXPECT_EQ(meta["samples"], 4 * 85);
  EXPECT_EQ(std::filesystem::file_size(dir / "ds/samples.f32"), 4u * 85u * 1072u * 4u);
  long first = 0;
  for (const auto& e : meta["episodes"]) {
    EXPECT_EQ(e["first_sample"], first);
    first += e["samples"].get<long>();
  }
  const auto bad = run_iaplan("dataset --logs " + dir / "ds" + " --out " + dir / "ds2");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.output.find("no manifest.json"), std::string::npos) << bad.output;
}
