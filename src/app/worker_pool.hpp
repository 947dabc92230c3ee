#pragma once
// Runs numbered tasks in a pool of forked worker processes (libsumo: one simulation per process, not
// thread-safe), with progress (done, rate, ETA) on stderr. Each task writes its own outputs; the pool only
// learns whether it succeeded. Everything the tasks need is built before the fork and inherited.

#include <chrono>
#include <functional>
#include <map>
#include <string>

namespace iaplan::app {

/// Progress and ETA on stderr, at most twice a second.
class Progress {
 public:
  Progress(int total, bool enabled, std::string unit);
  void done(bool ok);
  double elapsed_s() const;
  int ok() const { return ok_; }
  int failed() const { return failed_; }

 private:
  int total_;
  bool enabled_;
  std::string unit_;
  int ok_ = 0;
  int failed_ = 0;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_{};
};

/// Runs tasks 0 … count − 1: in this process when jobs ≤ 1, else in `jobs` forked workers (task k on worker
/// k mod jobs). `run(k)` returns whether task k succeeded and must not throw for a task's own failure.
/// Returns, for every task that no worker reported (the worker died or ended early), why.
std::map<int, std::string> run_in_workers(int count, int jobs, const std::function<bool(int)>& run, Progress& progress);

}  // namespace iaplan::app
