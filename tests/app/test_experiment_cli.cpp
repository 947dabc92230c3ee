// iaplan experiment as users run it: real SUMO, the shipped models, a few paired encounters.
#include "app/cli_helpers.hpp"

#include <nlohmann/json.hpp>

#include <regex>
#include <sstream>

using namespace iaplan::test;

namespace {

/// configs/default.yaml with absolute paths, shorter episodes and an MPC deadline that a loaded CI machine
/// cannot hit (timing must not decide the comparison).
std::string test_config(const ScratchDir& dir) {
  std::string text = slurp(std::string(IAPLAN_CONFIG_DIR) + "/default.yaml");
  text = std::regex_replace(text, std::regex(R"(\.\./)"), std::string(IAPLAN_SOURCE_DIR) + "/");
  text = std::regex_replace(text, std::regex(R"(duration_s: 20\.0)"), "duration_s: 12.0");
  text = std::regex_replace(text, std::regex(R"(deadline_s: 0\.02)"), "deadline_s: 1.0");
  const std::string path = dir / "experiment.yaml";
  write_text(path, text);
  return path;
}

std::string experiment(const std::string& config, int episodes, const std::string& out, const std::string& extra) {
  return "experiment --config " + config + " --episodes " + std::to_string(episodes) + " --out " + out + " --quiet " +
         extra;
}

// The wall-clock measurements (MPC solve times) and the checksums over them are the only outputs that may
// differ between equal runs; everything else must be identical.
std::string without_timing(const std::string& name, const std::string& text) {
  std::string out;
  std::istringstream in(text);
  std::string line;
  const bool episode_csv = name.find("/episodes/") != std::string::npos;
  while (std::getline(in, line)) {
    if (episode_csv) {
      std::vector<std::string> cells;
      std::stringstream cs(line);
      std::string cell;
      while (std::getline(cs, cell, ',')) {
        cells.push_back(cell);
      }
      if (cells.size() > 16) {
        cells[16] = "T";  // solve_time_s
      }
      line.clear();
      for (std::size_t i = 0; i < cells.size(); ++i) {
        line += (i ? "," : "") + cells[i];
      }
    } else if (name.find("metrics.csv") != std::string::npos) {
      line = line.substr(0, line.rfind(','));  // mean_solve_time_s is the last column
    } else if (line.find("mean_solve_time_s") != std::string::npos || line.find("\"checksum\"") != std::string::npos) {
      line = "T";
    }
    out += line + "\n";
  }
  return out;
}

std::map<std::string, std::string> comparable(const std::filesystem::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& [name, text] : tree(dir)) {
    out[name] = without_timing(name, text);
  }
  return out;
}

}  // namespace

TEST(ExperimentCli, PairedRunsAreIdenticalAcrossJobsAndShards) {
  ScratchDir dir;
  const std::string config = test_config(dir);
  const auto a = run_iaplan(experiment(config, 4, dir / "a", "--jobs 1"));
  ASSERT_EQ(a.exit_code, 0) << a.output;
  ASSERT_EQ(run_iaplan(experiment(config, 4, dir / "b", "--jobs 2")).exit_code, 0);
  ASSERT_EQ(run_iaplan(experiment(config, 4, dir / "s1", "--shard 1/2")).exit_code, 0);
  ASSERT_EQ(run_iaplan(experiment(config, 4, dir / "s2", "--shard 2/2")).exit_code, 0);
  const auto merged = run_iaplan("merge --out " + dir / "m" + " " + dir / "s1" + " " + dir / "s2");
  ASSERT_EQ(merged.exit_code, 0) << merged.output;

  const auto ta = comparable(dir / "a");
  EXPECT_EQ(ta, comparable(dir / "b"));
  EXPECT_EQ(ta, comparable(dir / "m"));
  // 4 encounters × 2 variants: 2 on each speed class, every one in metrics.csv and summary.md.
  EXPECT_EQ(ta.count("runs/low/with_uncertainty/episodes/ep000000.csv"), 1u);
  EXPECT_EQ(ta.count("runs/high/without_uncertainty/episodes/ep000003.csv"), 1u);
  EXPECT_EQ(ta.count("runs/high/with_uncertainty/predictions/ep000001.csv"), 1u);
  const std::string metrics = slurp(dir / "a/metrics.csv");
  EXPECT_EQ(std::count(metrics.begin(), metrics.end(), '\n'), 1 + 8);
  EXPECT_EQ(metrics.rfind("episode,variant,speed_class,status,collision,at_fault_collision,safety_violation,", 0), 0u);
  const std::string summary = slurp(dir / "a/summary.md");
  for (const char* needle :
       {"## Speed class: low", "## Speed class: high", "## Speed class: all", "| safety_violation |",
        "without_uncertainty − with_uncertainty", "| lane_change_completed |"}) {
    EXPECT_NE(summary.find(needle), std::string::npos) << needle;
  }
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
  EXPECT_EQ(comparable(dir / "cut"), comparable(dir / "whole"));
  // Resuming a finished experiment with another variant list is refused, naming it.
  const auto other = run_iaplan(experiment(config, 2, dir / "cut", "--resume --variants with_uncertainty"));
  EXPECT_EQ(other.exit_code, 2);
  EXPECT_NE(other.output.find("variants: [\"with_uncertainty\",\"without_uncertainty\"] there"), std::string::npos)
      << other.output;
}
