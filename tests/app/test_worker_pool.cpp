// The worker pool on its own: function tasks in this process and in forked workers (results, reported
// failures, lost workers), a clean stop on SIGINT, and command tasks (this test binary started again).
#include "app/cli_helpers.hpp"
#include "iaplan/runs/worker_pool.hpp"

#include <chrono>
#include <csignal>
#include <cstdlib>
#include <set>
#include <string>
#include <thread>
#include <unistd.h>
#include <vector>

namespace runs = iaplan::runs;
using iaplan::test::ScratchDir;
using iaplan::test::slurp;
using iaplan::test::write_text;

namespace {

/// Task k writes file k; tasks 3 and 4 fail (4 by returning false, 3 by dying); task 5 exits on its own.
bool marked_task(const ScratchDir& dir, int k) {
  write_text(dir / std::to_string(k), "task " + std::to_string(k));
  if (k == 3) {
    std::abort();
  }
  if (k == 5) {
    ::_exit(7);
  }
  return k != 4;
}

}  // namespace

TEST(WorkerPool, FunctionTasksRunOnceEachAndLostWorkersAreNamed) {
  for (const int jobs : {2, 3}) {
    ScratchDir dir;
    runs::Progress progress(8, false, "tasks");
    std::vector<int> ended;
    runs::PoolOptions options;
    options.jobs = jobs;
    options.progress = &progress;
    options.on_done = [&](int k, const runs::WorkerOutcome&) { ended.push_back(k); };
    const auto run = [&](int k) { return marked_task(dir, k); };
    const runs::PoolResult r = runs::run_in_workers(8, run, options);
    for (int k = 0; k < 8; ++k) {
      EXPECT_EQ(slurp(dir.path() / std::to_string(k)), "task " + std::to_string(k)) << k;
    }
    EXPECT_EQ(std::set<int>(ended.begin(), ended.end()).size(), 8u);
    EXPECT_EQ(progress.ok(), 5) << jobs;
    EXPECT_EQ(progress.failed(), 3) << jobs;
    // A reported failure (task 4) is not lost; a worker that died or exited on its own is, with the reason.
    ASSERT_EQ(r.lost.size(), 2u) << jobs;
    EXPECT_EQ(r.lost.at(3), "worker process killed by signal " + std::to_string(SIGABRT));
    EXPECT_EQ(r.lost.at(5), "worker process exited with code 7");
    EXPECT_EQ(r.stop_signal, 0);
    EXPECT_TRUE(r.not_started.empty());
  }
}

TEST(WorkerPool, OneJobRunsTheTasksInThisProcess) {
  const pid_t self = ::getpid();
  std::vector<int> order;
  runs::Progress progress(4, false, "tasks");
  runs::PoolOptions options;
  options.progress = &progress;
  const runs::PoolResult r = runs::run_in_workers(
      4,
      [&](int k) {
        EXPECT_EQ(::getpid(), self);
        order.push_back(k);
        return k != 2;
      },
      options);
  EXPECT_EQ(order, (std::vector<int>{0, 1, 2, 3}));
  EXPECT_EQ(progress.ok(), 3);
  EXPECT_EQ(progress.failed(), 1);
  EXPECT_TRUE(r.lost.empty());
}

TEST(WorkerPool, SigintStopsStartingTasksAndIsForwardedToTheRunningOnes) {
  ScratchDir dir;
  runs::PoolOptions options;
  options.jobs = 2;
  options.stop_on_signal = true;
  // Task 0 interrupts the pool and waits to be interrupted itself; the others sleep long enough to be running.
  const runs::PoolResult r = runs::run_in_workers(
      20,
      [&](int k) {
        if (k == 0) {
          ::kill(::getppid(), SIGINT);
        }
        std::this_thread::sleep_for(std::chrono::seconds(k == 0 ? 30 : 1));
        write_text(dir / std::to_string(k), "finished");
        return true;
      },
      options);
  EXPECT_EQ(r.stop_signal, SIGINT);
  EXPECT_FALSE(r.not_started.empty());
  EXPECT_LE(r.not_started.size(), 19u);
  EXPECT_EQ(r.lost.at(0), "worker process killed by signal " + std::to_string(SIGINT));  // default handler
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "0"));
  // The pool's handler is gone: SIGINT has its previous disposition again.
  struct sigaction now {};
  sigaction(SIGINT, nullptr, &now);
  EXPECT_EQ(now.sa_handler, SIG_DFL);
}

// A command task of the next test (this binary started again): fails when the job's environment asks for it.
TEST(WorkerPool, JobHelperFailsWhenAsked) {
  if (const char* reason = std::getenv("IAPLAN_TEST_POOL_FAIL")) {
    FAIL() << reason;
  }
}

TEST(WorkerPool, CommandTasksAreThisBinaryWithTheirArgumentsAndLogs) {
  ScratchDir dir;
  const std::vector<runs::WorkerJob> jobs = {
      {"passes", {"--gtest_filter=NoSuchTest"}, dir.path() / "logs" / "passes.log"},
      {"fails", {"--gtest_filter=WorkerPool.JobHelperFailsWhenAsked"}, dir.path() / "logs" / "fails.log"},
  };
  std::vector<runs::WorkerOutcome> outcomes(jobs.size());
  runs::PoolOptions options;
  options.jobs = 2;
  options.on_done = [&](int k, const runs::WorkerOutcome& o) { outcomes[static_cast<std::size_t>(k)] = o; };
  ::setenv("IAPLAN_TEST_POOL_FAIL", "failing on purpose", 1);  // the jobs inherit this process's environment
  const runs::PoolResult r = runs::run_in_workers(jobs, options);
  ::unsetenv("IAPLAN_TEST_POOL_FAIL");
  EXPECT_TRUE(outcomes[0].ok());
  EXPECT_EQ(outcomes[1].exit_code, 1);
  EXPECT_EQ(outcomes[1].describe(), "exited with code 1");
  EXPECT_TRUE(r.lost.empty());
  EXPECT_NE(slurp(jobs[1].log).find("failing on purpose"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "logs" / "fails.log.part"));
  EXPECT_EQ(runs::job_command_line(jobs[1]), "iaplan --gtest_filter=WorkerPool.JobHelperFailsWhenAsked");
  EXPECT_EQ(runs::job_command_line({"q", {"train", "--out", "a b.pt", ""}, {}}), "iaplan train --out 'a b.pt' ''");
}
