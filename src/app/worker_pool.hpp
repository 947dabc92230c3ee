#pragma once
// Worker processes for commands that run other iaplan commands (compare-predictors): each job is this binary
// started again with its own arguments, so a job is exactly what a user would type, and libtorch's thread
// pools never cross a fork.

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace iaplan::app {

struct WorkerJob {
  std::string id;                 ///< for messages
  std::vector<std::string> args;  ///< arguments after the program name, e.g. {"train", "--stage", ...}
  std::filesystem::path log;      ///< stdout and stderr; written as LOG.part and renamed when the job ends
};

struct WorkerOutcome {
  int exit_code = -1;  ///< the job's exit status, or -1 if it was killed by a signal
  int signal = 0;      ///< the signal that killed it, 0 otherwise
  bool ok() const { return exit_code == 0; }
};

struct WorkerPoolResult {
  int stop_signal = 0;  ///< SIGINT/SIGTERM received by this process (forwarded to the running jobs), else 0
  std::vector<std::string> not_started;  ///< jobs left unstarted after a stop
};

/// Runs `jobs` in order with at most `parallel` at a time (the executable is /proc/self/exe). On SIGINT or
/// SIGTERM no further job is started, the signal is forwarded to the running ones and their ends are awaited.
/// `on_done` is called in this process for every finished job. Throws std::runtime_error if a process cannot
/// be started.
WorkerPoolResult run_worker_jobs(const std::vector<WorkerJob>& jobs, int parallel,
                                 const std::function<void(const WorkerJob&, const WorkerOutcome&)>& on_done);

/// The command line of a job as a shell would show it (program name "iaplan").
std::string job_command_line(const WorkerJob& job);

}  // namespace iaplan::app
