// iaplan experiment as users run it: real SUMO, the shipped models, a few paired encounters.
#include "app/cli_helpers.hpp"

#include <nlohmann/json.hpp>

#include <regex>
#include <sstream>

using namespace iaplan::test;

namespace {

/// configs/default.yaml with absolute paths and shorter episodes.
std::string test_config(const ScratchDir& dir) {
  std::string text = slurp(std::string(IAPLAN_CONFIG_DIR) + "/default.yaml");
  text = std::regex_replace(text, std::regex(R"(\.\./)"), std::string(IAPLAN_SOURCE_DIR) + "/");
  text = std::regex_replace(text, std::regex(R"(duration_s: 20\.0)"), "duration_s: 12.0");
  const std::string path = dir / "experiment.yaml";
  write_text(path, text);
  return path;
}

std::string experiment(const std::string& config, int episodes, const std::string& out, const std::string& extra) {
  return "experiment --config " + config + " --episodes " + std::to_string(episodes) + " --out " + out + " --quiet " +
         extra;
}

/// Every file of an experiment directory but the wall-time reports (timing.csv, timing/): those are the only
/// outputs allowed to differ between equal runs, and nothing else reads them.
std::map<std::string, std::string> results_of(const std::filesystem::path& dir) { return tree(dir); }

/// Processes that spin on every core while alive, as other jobs on a shared node (started and stopped here).
class BusyLoops {
 public:
  explicit BusyLoops(int n) {
    for (int i = 0; i < n; ++i) {
      const pid_t pid = ::fork();
      if (pid == 0) {
        volatile unsigned long spin = 0;
        for (;;) {
          spin = spin + 1;
        }
      }
      pids_.push_back(pid);
    }
  }
  ~BusyLoops() {
    for (const pid_t pid : pids_) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, nullptr, 0);
    }
  }
  BusyLoops(const BusyLoops&) = delete;
  BusyLoops& operator=(const BusyLoops&) = delete;

 private:
  std::vector<pid_t> pids_;
};

}  // namespace

// The shipped configuration as users run it: the same bytes (episode logs, prediction logs, manifests with
// their checksums, metrics.csv, summary.md) with one worker or two, as two shards merged, interrupted by
// Ctrl-C and resumed, and with two busy-loop processes loading both cores. Nothing in a run reads a clock.
TEST(ExperimentCli, ShippedConfigGivesTheSameBytesWhateverTheJobsShardsInterruptionAndLoad) {
  ScratchDir dir;
  const std::string config = std::string(IAPLAN_CONFIG_DIR) + "/default.yaml";
  constexpr int kEpisodes = 6;
  const auto a = run_iaplan(experiment(config, kEpisodes, dir / "a", "--jobs 1"));
  ASSERT_EQ(a.exit_code, 0) << a.output;
  ASSERT_EQ(run_iaplan(experiment(config, kEpisodes, dir / "b", "--jobs 2")).exit_code, 0);
  ASSERT_EQ(run_iaplan(experiment(config, kEpisodes, dir / "s1", "--shard 1/2")).exit_code, 0);
  ASSERT_EQ(run_iaplan(experiment(config, kEpisodes, dir / "s2", "--shard 2/2")).exit_code, 0);
  const auto merged = run_iaplan("merge --out " + dir / "m" + " " + dir / "s1" + " " + dir / "s2");
  ASSERT_EQ(merged.exit_code, 0) << merged.output;
  // Interrupted after a few runs, then resumed.
  const pid_t pid = start_iaplan(experiment(config, kEpisodes, dir / "cut", "--jobs 2"), dir / "cut.log");
  await_parts(dir / "cut", 3);
  ::kill(-pid, SIGINT);
  const int cut_exit = wait_exit_code(pid);
  const auto resumed = run_iaplan(experiment(config, kEpisodes, dir / "cut", "--jobs 2 --resume"));
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  // Both cores busy with other work.
  {
    const BusyLoops load(2);
    const auto loaded = run_iaplan(experiment(config, kEpisodes, dir / "loaded", "--jobs 2"));
    ASSERT_EQ(loaded.exit_code, 0) << loaded.output;
  }

  const auto ra = results_of(dir / "a");
  for (const char* other : {"b", "m", "cut", "loaded"}) {
    const auto ro = results_of(dir / other);
    EXPECT_EQ(ro.size(), ra.size()) << other;
    for (const auto& [name, text] : ra) {
      const auto it = ro.find(name);
      ASSERT_NE(it, ro.end()) << other << " has no " << name;
      EXPECT_TRUE(it->second == text) << other << ": " << name << " differs";
    }
  }
  EXPECT_EQ(cut_exit, 130) << "not interrupted: " << slurp(dir / "cut.log");
  // The wall times are reported, in their own files.
  EXPECT_TRUE(std::filesystem::exists(dir / "a/timing.csv"));
  EXPECT_TRUE(std::filesystem::exists(dir / "a/runs/low/with_uncertainty/timing/ep000000.json"));
  // 6 encounters × 2 variants: 3 on each speed class, every one in metrics.csv and summary.md.
  EXPECT_EQ(ra.count("runs/low/with_uncertainty/episodes/ep000000.csv"), 1u);
  EXPECT_EQ(ra.count("runs/high/without_uncertainty/episodes/ep000003.csv"), 1u);
  EXPECT_EQ(ra.count("runs/high/with_uncertainty/predictions/ep000001.csv"), 1u);
  const std::string metrics = ra.at("metrics.csv");
  EXPECT_EQ(std::count(metrics.begin(), metrics.end(), '\n'), 1 + 2 * kEpisodes);
  EXPECT_EQ(metrics.rfind("episode,variant,speed_class,status,crash,collision,at_fault_collision,road_departure,", 0),
            0u);
  const std::string summary = ra.at("summary.md");
  for (const char* needle : {"## Speed class: low", "## Speed class: high", "## Speed class: all", "| crash |",
                             "| road_departure |", "| safety_violation |", "without_uncertainty − with_uncertainty",
                             "| lane_change_completed |", "| mpc_unchecked_constraints |"}) {
    EXPECT_NE(summary.find(needle), std::string::npos) << needle;
  }
  EXPECT_EQ(summary.find("solve_time"), std::string::npos);             // no wall time among the results
  EXPECT_NE(a.output.find("# Experiment summary"), std::string::npos);  // printed as well
}

TEST(ExperimentCli, VariantsSeeTheSameEncounter) {
  // The paired design: every variant starts from the same HDV initial conditions and SUMO seed.
  ScratchDir dir;
  const std::string config = test_config(dir);
  ASSERT_EQ(run_iaplan(experiment(config, 2, dir / "x", "--variants with_uncertainty,without_uncertainty,sumo_driver"))
                .exit_code,
            0);
  for (const char* cls : {"low", "high"}) {
    const std::string ep = std::string(cls) == "low" ? "ep000000" : "ep000001";
    std::string first_target_row;
    nlohmann::json first_summary;
    for (const char* variant : {"with_uncertainty", "without_uncertainty", "sumo_driver"}) {
      const std::string run = dir / "x/runs/" + cls + "/" + variant;
      std::istringstream csv(slurp(run + "/episodes/" + ep + ".csv"));
      std::string line;
      std::string target_row;
      while (std::getline(csv, line)) {
        if (line.find(",target,HDV,") != std::string::npos) {
          target_row = line;
          break;
        }
      }
      const auto m = nlohmann::json::parse(slurp(run + "/manifest.json"));
      const auto& s = m["episodes"][0]["summary"];
      if (first_target_row.empty()) {
        first_target_row = target_row;
        first_summary = s;
        continue;
      }
      EXPECT_EQ(target_row, first_target_row) << variant;
      EXPECT_EQ(s["sumo_seed"], first_summary["sumo_seed"]) << variant;
      EXPECT_EQ(s["kind"], first_summary["kind"]) << variant;
      EXPECT_EQ(s["target_lane"], first_summary["target_lane"]) << variant;
    }
  }
}

TEST(ExperimentCli, UnknownVariantAndBadEpisodesAreNamed) {
  ScratchDir dir;
  const std::string config = test_config(dir);
  const auto unknown = run_iaplan(experiment(config, 2, dir / "u", "--variants with_uncertainty,magic"));
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_NE(unknown.output.find("unknown variant 'magic'"), std::string::npos) << unknown.output;
  EXPECT_NE(unknown.output.find("cv_predictor"), std::string::npos) << unknown.output;  // lists the known ones
  const auto none = run_iaplan(experiment(config, 0, dir / "z", ""));
  EXPECT_EQ(none.exit_code, 2);
  EXPECT_NE(none.output.find("--episodes"), std::string::npos) << none.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "u/manifest.json"));
}

TEST(ExperimentCli, SigtermThenResumeGivesTheUninterruptedExperiment) {
  ScratchDir dir;
  const std::string config = test_config(dir);
  ASSERT_EQ(run_iaplan(experiment(config, 2, dir / "whole", "--jobs 2")).exit_code, 0);

  const pid_t pid = start_iaplan(experiment(config, 2, dir / "cut", "--jobs 2"), dir / "cut.log");
  await_parts(dir / "cut", 1);
  ::kill(pid, SIGTERM);  // the parent only: it stops its workers itself
  EXPECT_EQ(wait_exit_code(pid), 143) << slurp(dir / "cut.log");
  const std::string log = slurp(dir / "cut.log");
  EXPECT_NE(log.find("interrupted by SIGTERM"), std::string::npos) << log;
  EXPECT_NE(log.find("--resume"), std::string::npos) << log;
  EXPECT_FALSE(std::filesystem::exists(dir / "cut/summary.md"));
  EXPECT_FALSE(std::filesystem::exists(dir / "cut/manifest.json"));
  EXPECT_LT(count_files(dir / "cut", "/.parts/"), 4) << "the experiment was not interrupted";

  const auto resumed = run_iaplan(experiment(config, 2, dir / "cut", "--jobs 2 --resume"));
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("complete and kept"), std::string::npos) << resumed.output;
  EXPECT_EQ(results_of(dir / "cut"), results_of(dir / "whole"));
  // Resuming a finished experiment with another variant list is refused, naming it.
  const auto other = run_iaplan(experiment(config, 2, dir / "cut", "--resume --variants with_uncertainty"));
  EXPECT_EQ(other.exit_code, 2);
  EXPECT_NE(other.output.find("variants: [\"with_uncertainty\",\"without_uncertainty\"] there"), std::string::npos)
      << other.output;
}

// A road set (docs/roads.md) as users run it: the shipped merge config on three roads of the family, episode i on
// road i mod 3; summary.md starts with the per-road table (a row per road and variant, then the pooled rows) and
// the runs sit under runs/<road>/<variant>/. The held-out set file names its ten roads.
TEST(ExperimentCli, RoadSetRunsEachRoadAndReportsPerRoadAndPooled) {
  ScratchDir dir;
  const std::string roads = std::string(IAPLAN_SOURCE_DIR) + "/sumo_scenarios/roads/";
  write_text(dir / "three.json", "{\"description\": \"three roads\", \"roads\": {\"t01\": \"" + roads +
                                     "t01/t01.sumocfg\", \"h01\": \"" + roads + "h01/h01.sumocfg\", \"h04\": \"" +
                                     roads + "h04/h04.sumocfg\"}}");
  const std::string config = std::string(IAPLAN_CONFIG_DIR) + "/merge.yaml";
  const auto r = run_iaplan(experiment(
      config, 6, dir / "out", "--roads " + dir / "three.json" + " --variants with_uncertainty,sumo_driver --jobs 2"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string summary = slurp(dir / "out/summary.md");
  EXPECT_NE(summary.find("## Per road"), std::string::npos) << summary;
  for (const std::string road : {"t01", "h01", "h04", "all"}) {
    EXPECT_NE(summary.find("| " + road + " | with_uncertainty | "), std::string::npos) << road;
    EXPECT_NE(summary.find("## Speed class: " + road), std::string::npos) << road;
  }
  EXPECT_NE(summary.find("| all | sumo_driver | 6 / 0 |"), std::string::npos) << summary;
  EXPECT_TRUE(std::filesystem::exists(dir / "out/runs/h01/with_uncertainty/episodes/ep000001.csv"));
  EXPECT_FALSE(std::filesystem::exists(dir / "out/runs/h01/with_uncertainty/episodes/ep000000.csv"));

  const auto heldout = run_iaplan(experiment(config, 1, dir / "h",
                                             "--roads " + roads +
                                                 "heldout.json --shard 1/8 "
                                                 "--variants sumo_driver"));
  ASSERT_EQ(heldout.exit_code, 0) << heldout.output;
  const std::string h = slurp(dir / "h/summary.md");
  for (int i = 1; i <= 10; ++i) {
    const std::string road = (i < 10 ? "h0" : "h") + std::to_string(i);
    EXPECT_NE(h.find("## Speed class: " + road), std::string::npos) << road;
  }
}

TEST(ExperimentCli, BadRoadSetIsRefusedNamingTheFileAndEveryKey) {
  ScratchDir dir;
  write_text(dir / "bad.json", "{\"road\": {}, \"roads\": {\"x\": \"missing.sumocfg\"}}");
  const std::string config = std::string(IAPLAN_CONFIG_DIR) + "/merge.yaml";
  const auto r = run_iaplan(experiment(config, 2, dir / "out", "--roads " + dir / "bad.json"));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("bad.json"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("roads.x"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("missing.sumocfg"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("road"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "out"));
  const auto both = run_iaplan(experiment(config, 2, dir / "out", "--roads " + dir / "bad.json --scenario x.sumocfg"));
  EXPECT_NE(both.exit_code, 0);
  EXPECT_NE(both.output.find("excludes"), std::string::npos) << both.output;
}
