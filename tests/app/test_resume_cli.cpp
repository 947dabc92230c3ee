// Interrupt, resume and faults of batch runs as users meet them: Ctrl-C to the process group, SIGTERM to
// the parent, a worker SIGKILLed from outside, a resumed run against another seed (real SUMO, headless).
#include "app/cli_helpers.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <csignal>
#include <fcntl.h>
#include <regex>
#include <sstream>
#include <thread>
#include <unistd.h>
#include <utility>
#include <vector>

using namespace iaplan::test;
namespace fs = std::filesystem;

namespace {

const std::string kHdvConfig = std::string(IAPLAN_CONFIG_DIR) + "/hdv_dataset.yaml";

/// A process's state letter from /proc (R, S, T stopped, Z exited, ...), or '?' when it is gone.
char state_of(pid_t pid) {
  const std::string stat = slurp("/proc/" + std::to_string(pid) + "/stat");
  const auto close = stat.rfind(')');
  return close == std::string::npos || close + 2 >= stat.size() ? '?' : stat[close + 2];
}

/// When process `pid` started (clock ticks since boot; /proc/PID/stat field 22), 0 if unknown.
unsigned long long start_time_of(pid_t pid) {
  const std::string stat = slurp("/proc/" + std::to_string(pid) + "/stat");
  const auto close = stat.rfind(')');
  if (close == std::string::npos) {
    return 0;
  }
  std::istringstream fields(stat.substr(close + 2));  // field 3 (state) onwards
  std::string field;
  for (int i = 3; i <= 22 && (fields >> field); ++i) {
  }
  try {
    return std::stoull(field);
  } catch (const std::exception&) {
    return 0;
  }
}

/// The worker processes of `parent` (children whose parent is it).
std::vector<pid_t> children_of(pid_t parent) {
  std::vector<pid_t> out;
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string name = e.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) {
      continue;
    }
    const std::string stat = slurp(e.path() / "stat");
    const auto close = stat.rfind(')');
    if (close == std::string::npos) {
      continue;
    }
    std::istringstream rest(stat.substr(close + 2));
    std::string state;
    pid_t ppid = 0;
    rest >> state >> ppid;
    if (ppid == parent) {
      out.push_back(std::stoi(name));
    }
  }
  return out;
}

std::string generate(int episodes, const std::string& out, const std::string& extra = "") {
  return "generate --config " + kHdvConfig + " --episodes " + std::to_string(episodes) + " --jobs 2 --out " + out +
         " --quiet --max-failed 1000 " + extra;
}

}  // namespace

TEST(ResumeCli, CtrlCThenResumeGivesTheUninterruptedGenerateByteForByte) {
  ScratchDir dir;
  ASSERT_EQ(run_iaplan(generate(240, dir / "whole")).exit_code, 0);
  const auto whole = tree(dir / "whole");

  const pid_t pid = start_iaplan(generate(240, dir / "cut"), dir / "cut.log");
  await_parts(dir / "cut", 20);
  ::kill(-pid, SIGINT);  // Ctrl-C: the whole process group
  EXPECT_EQ(wait_exit_code(pid), 130) << slurp(dir / "cut.log");
  const std::string log = slurp(dir / "cut.log");
  EXPECT_NE(log.find("interrupted by SIGINT"), std::string::npos) << log;
  EXPECT_NE(log.find("--resume"), std::string::npos) << log;
  // No manifest yet, the record of what is done, and every file under a final name complete.
  EXPECT_FALSE(fs::exists(dir / "cut/manifest.json"));
  EXPECT_TRUE(fs::exists(dir / "cut/progress.json"));
  const auto cut = tree(dir / "cut");
  int episodes_there = 0;
  for (const auto& [name, text] : cut) {
    if (name.rfind("episodes/", 0) == 0 && name.find(".tmp") == std::string::npos) {
      ++episodes_there;
      EXPECT_EQ(text, whole.at(name)) << name;
    }
  }
  EXPECT_GE(episodes_there, 20);
  EXPECT_LT(episodes_there, 240) << "the run was not interrupted early enough to test anything";

  const auto resumed = run_iaplan(generate(240, dir / "cut", "--resume"));
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("complete and kept"), std::string::npos) << resumed.output;
  EXPECT_EQ(tree(dir / "cut"), whole);
}

TEST(ResumeCli, SigkilledWorkerFailsOneEpisodeTheBatchFinishesAndResumeRedoesIt) {
  ScratchDir dir;
  const pid_t pid = start_iaplan(generate(160, dir / "o"), dir / "o.log");
  await_parts(dir / "o", 10);
  // Stop a worker that is still inside its episode (a stopped process cannot finish it), then kill it. The
  // newest worker first: an older one may have written its episode's result already and be on its way out, and
  // killing it then loses nothing (seen on a loaded machine, where a worker's exit takes a while).
  bool killed_one = false;
  for (int tries = 0; tries < 500 && !killed_one; ++tries) {
    std::vector<std::pair<unsigned long long, pid_t>> workers;  // (start time, pid), newest first
    for (const pid_t worker : children_of(pid)) {
      workers.emplace_back(start_time_of(worker), worker);
    }
    std::sort(workers.rbegin(), workers.rend());
    for (const auto& [started, worker] : workers) {
      if (state_of(worker) != 'R') {
        continue;
      }
      ::kill(worker, SIGSTOP);
      for (int i = 0; i < 50 && state_of(worker) != 'T' && state_of(worker) != 'Z' && state_of(worker) != '?'; ++i) {
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
      if (state_of(worker) == 'T') {
        ::kill(worker, SIGKILL);
        killed_one = true;
        break;
      }
      ::kill(worker, SIGCONT);  // not stopped in time: leave it running
    }
  }
  ASSERT_TRUE(killed_one);
  EXPECT_EQ(wait_exit_code(pid), 0) << slurp(dir / "o.log");
  const auto m = nlohmann::json::parse(slurp(dir / "o/manifest.json"));
  ASSERT_EQ(m["episodes"].size(), 160u);
  int killed = 0;
  for (const auto& e : m["episodes"]) {
    killed += e.value("reason", "") == "worker process killed by signal 9" ? 1 : 0;
  }
  EXPECT_EQ(killed, 1) << "one worker killed loses exactly its own episode; the others run in new workers";

  // --resume redoes it, giving the run that nothing interrupted.
  ASSERT_EQ(run_iaplan(generate(160, dir / "o", "--resume")).exit_code, 0);
  ASSERT_EQ(run_iaplan(generate(160, dir / "whole")).exit_code, 0);
  EXPECT_EQ(tree(dir / "o"), tree(dir / "whole"));
}

TEST(ResumeCli, ResumeRefusesAnotherRunNamingTheDifferenceAndKeepsItsFiles) {
  ScratchDir dir;
  ASSERT_EQ(run_iaplan(generate(4, dir / "o")).exit_code, 0);
  const auto before = tree(dir / "o");
  const auto r = run_iaplan(generate(4, dir / "o", "--resume --seed 8"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("holds a different run"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("seed: 7 there, 8 in this run"), std::string::npos) << r.output;
  const auto other = run_iaplan(generate(5, dir / "o", "--resume"));
  EXPECT_EQ(other.exit_code, 2);
  EXPECT_NE(other.output.find("episodes_requested: 4 there, 5 in this run"), std::string::npos) << other.output;
  EXPECT_EQ(tree(dir / "o"), before);
  // A finished run is not started again by accident either.
  const auto again = run_iaplan(generate(4, dir / "o"));
  EXPECT_EQ(again.exit_code, 2);
  EXPECT_NE(again.output.find("--resume"), std::string::npos) << again.output;
  EXPECT_EQ(tree(dir / "o"), before);
}

TEST(ResumeCli, ResumedRunRedoesAnEpisodeWhoseLogWasDamaged) {
  ScratchDir dir;
  ASSERT_EQ(run_iaplan(generate(6, dir / "o")).exit_code, 0);
  const auto before = tree(dir / "o");
  const fs::path log = dir.path() / "o/episodes/ep000002.csv";
  const std::string text = slurp(log);
  write_text(log, text.substr(0, text.size() / 2));  // a truncated copy, say
  const auto r = run_iaplan(generate(6, dir / "o", "--resume"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("5 of 6 episodes complete and kept, 1 to run"), std::string::npos) << r.output;
  EXPECT_EQ(tree(dir / "o"), before);
}

TEST(ResumeCli, FullDiskStopsTheRunNamingTheFileAndResumeFinishesItAfterwards) {
  ScratchDir dir;
  const fs::path small = dir.path() / "small";
  fs::create_directories(small);
  // A 300 kB file system: room for a couple of episodes. Needs the right to mount (root in CI and here).
  if (std::system(("mount -t tmpfs -o size=300k tmpfs " + small.string() + " 2>/dev/null").c_str()) != 0) {
    GTEST_SKIP() << "cannot mount a small tmpfs here (not root?)";
  }
  struct Unmount {
    fs::path p;
    ~Unmount() { std::system(("umount " + p.string()).c_str()); }
  } unmount{small};
  ASSERT_EQ(run_iaplan(generate(24, dir / "whole")).exit_code, 0);
  const auto whole = tree(dir / "whole");
  const std::string out = (small / "o").string();
  const auto full = run_iaplan(generate(24, out));
  EXPECT_EQ(full.exit_code, 1) << full.output;
  EXPECT_NE(full.output.find("failed writing '" + out + "/episodes/"), std::string::npos) << full.output;
  EXPECT_NE(full.output.find("(disk full?)"), std::string::npos) << full.output;
  EXPECT_NE(full.output.find("finished episodes are kept"), std::string::npos) << full.output;
  EXPECT_FALSE(fs::exists(small / "o/manifest.json"));
  for (const auto& [name, text] : tree(small / "o")) {  // what is there under a final name is complete
    if (name.rfind("episodes/", 0) == 0 && name.find(".tmp") == std::string::npos) {
      EXPECT_EQ(text, whole.at(name)) << name;
    }
  }
  // Room again: the same command with --resume completes the run as if nothing had happened.
  ASSERT_EQ(std::system(("mount -o remount,size=64m " + small.string()).c_str()), 0);
  const auto resumed = run_iaplan(generate(24, out, "--resume"));
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_EQ(tree(small / "o"), whole);
}
