#pragma once
// The worker pool of the commands that run many tasks: tasks 0 … count − 1, each in a child process of its
// own, at most `jobs` at a time, started in order as earlier ones end. A task is either
//  - a function (generate/simulate batches, experiment): run in a child forked from this process, so it
//    inherits everything built before (configs, policies, loaded models; libsumo: one simulation per process,
//    not thread-safe). Each task writes its own outputs; the pool only learns whether it succeeded; or
//  - an iaplan command (compare-predictors' `iaplan train` jobs): this binary started again with its own
//    arguments, so a job is exactly what a user would type, and libtorch's thread pools never cross a fork.
// Progress (done, rate, ETA) goes to stderr; optionally, SIGINT/SIGTERM stop the pool cleanly.

#include <chrono>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace iaplan::runs {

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

/// A task that is an iaplan command.
struct WorkerJob {
  std::string id;                 ///< for messages
  std::vector<std::string> args;  ///< arguments after the program name, e.g. {"train", "--stage", ...}
  std::filesystem::path log;      ///< stdout and stderr; written as LOG.part and renamed when the job ends
};

/// The command line of a job as a shell would show it (program name "iaplan").
std::string job_command_line(const WorkerJob& job);

/// How a task's process ended.
struct WorkerOutcome {
  int exit_code = -1;  ///< its exit status, or -1 if it was killed by a signal
  int signal = 0;      ///< the signal that killed it, 0 otherwise
  bool ok() const { return exit_code == 0; }
  /// "killed by signal N" or "exited with code N".
  std::string describe() const;
};

struct PoolOptions {
  /// Tasks at a time. Function tasks run in this process, one by one, when it is ≤ 1 or there is one task.
  int jobs = 1;
  Progress* progress = nullptr;  ///< told of every task's end, if given
  /// On SIGINT or SIGTERM start no further task, forward the signal to the running ones and await their end
  /// (for tasks that stop cleanly on it, such as `iaplan train`). Off: the signals keep their disposition.
  bool stop_on_signal = false;
  /// Called in this process when task k has ended, if given.
  std::function<void(int k, const WorkerOutcome&)> on_done;
};

struct PoolResult {
  /// Why, for every task whose process ended without a result of its own: killed by a signal, or (function
  /// tasks) exited other than by returning from `run`.
  std::map<int, std::string> lost;
  int stop_signal = 0;           ///< the SIGINT/SIGTERM that stopped the pool (stop_on_signal), else 0
  std::vector<int> not_started;  ///< tasks left unstarted after that stop (or after a task error)
  /// Function tasks whose `run` threw in a worker process (its message is on stderr). The first one stops
  /// the pool like a stop signal: it is not a task's own failure but, say, an output that cannot be written.
  std::vector<int> task_errors;
};

/// Function tasks: `run(k)` returns whether task k succeeded and must not throw for a task's own failure (in
/// a worker process an exception loses the task and stops the pool, see PoolResult::task_errors; in this
/// process it propagates). A task's outcome is exit code 0 when it succeeded. With stop_on_signal and one
/// job, a stop signal ends the run after the current task. Throws std::runtime_error if a worker process
/// cannot be started.
PoolResult run_in_workers(int count, const std::function<bool(int)>& run, const PoolOptions& options);

/// Command tasks: task k is `jobs[k]` (the executable is /proc/self/exe); its outcome is the command's exit
/// status. Throws std::runtime_error if a process cannot be started.
PoolResult run_in_workers(const std::vector<WorkerJob>& jobs, const PoolOptions& options);

}  // namespace iaplan::runs
