// The `iaplan tune-mpc` command end to end: a small search succeeds and prints the table and the best
// weights; a bad config exits with status 2 and names the offending key.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <sys/wait.h>

namespace {

struct CommandOutput {
  int status = -1;
  std::string output;
};

CommandOutput run(const std::string& args) {
  CommandOutput r;
  const std::string cmd = std::string(IAPLAN_BINARY) + " " + args + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  if (pipe == nullptr) {
    return r;
  }
  std::array<char, 512> buf{};
  while (fgets(buf.data(), buf.size(), pipe) != nullptr) {
    r.output += buf.data();
  }
  const int raw = pclose(pipe);
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  return r;
}

std::string write_config(const std::string& name, const std::string& text) {
  const auto dir = std::filesystem::temp_directory_path() / "iaplan_test_tune_mpc";
  std::filesystem::create_directories(dir);
  const auto path = dir / name;
  std::ofstream(path) << text;
  return path.string();
}

TEST(TuneMpcCli, SmallSearchPrintsTrialsAndBestWeights) {
  const std::string cfg = write_config("small.yaml",
                                       "mpc:\n  max_iterations: 80\n"
                                       "tune_mpc:\n  speeds_mps: [20.0]\n  duration_s: 5.0\n  max_evaluations: 5\n");
  const CommandOutput r = run("tune-mpc --config " + cfg);
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("weight_steer"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("<- best"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("best weights"), std::string::npos) << r.output;
}

TEST(TuneMpcCli, BadConfigNamesTheKey) {
  const std::string cfg = write_config("bad.yaml", "tune_mpc:\n  max_evaluations: 0\nmpc:\n  horizon: 10\n");
  const CommandOutput r = run("tune-mpc --config " + cfg);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("tune_mpc.max_evaluations"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("mpc.horizon"), std::string::npos) << r.output;
}

TEST(TuneMpcCli, MissingConfigIsRejected) {
  const CommandOutput missing = run("tune-mpc --config /nonexistent/control.yaml");
  EXPECT_NE(missing.status, 0);
  EXPECT_NE(missing.output.find("control.yaml"), std::string::npos) << missing.output;
}

}  // namespace
