#include "iaplan/runs/worker_pool.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <stdexcept>
#include <system_error>

namespace iaplan::runs {
namespace {

namespace fs = std::filesystem;

// Exit codes of a function task's worker process besides 0 (run(k) returned true).
constexpr int kTaskFailedExit = 10;  // run(k) returned false: the task reported its own failure
constexpr int kTaskThrewExit = 4;    // run(k) threw; its message is on stderr

volatile std::sig_atomic_t g_pool_signal = 0;

/// The first SIGINT/SIGTERM asks for a clean stop; a second one ends the process at once, as without the pool.
extern "C" void on_pool_signal(int signo) {
  if (g_pool_signal != 0) {
    std::signal(signo, SIG_DFL);
    std::raise(signo);
    return;
  }
  g_pool_signal = signo;
}

/// SIGINT and SIGTERM handled by the pool while it runs (PoolOptions::stop_on_signal); the previous handlers
/// come back when it ends, and in every forked worker before its task runs. A signal this process was started
/// ignoring (a background job of a non-interactive shell ignores SIGINT) stays ignored.
class StopSignals {
 public:
  explicit StopSignals(bool install) : installed_(install) {
    g_pool_signal = 0;
    if (!installed_) {
      return;
    }
    struct sigaction action {};
    action.sa_handler = on_pool_signal;
    sigemptyset(&action.sa_mask);
    sigaction(SIGINT, nullptr, &old_int_);
    sigaction(SIGTERM, nullptr, &old_term_);
    if (old_int_.sa_handler != SIG_IGN) {
      sigaction(SIGINT, &action, nullptr);
    }
    if (old_term_.sa_handler != SIG_IGN) {
      sigaction(SIGTERM, &action, nullptr);
    }
  }
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;
  ~StopSignals() { restore(); }

  void restore() {
    if (installed_) {
      sigaction(SIGINT, &old_int_, nullptr);
      sigaction(SIGTERM, &old_term_, nullptr);
      installed_ = false;
    }
  }

 private:
  bool installed_;
  struct sigaction old_int_ {};
  struct sigaction old_term_ {};
};

void pause_briefly() {
  timespec t{0, 10000000L};  // 10 ms; a signal ends it early
  ::nanosleep(&t, nullptr);
}

/// Tells options.progress and options.on_done that task k has ended.
void report(const PoolOptions& options, int k, const WorkerOutcome& outcome) {
  if (options.progress != nullptr) {
    options.progress->done(outcome.ok());
  }
  if (options.on_done) {
    options.on_done(k, outcome);
  }
}

/// The scheduler both kinds of task share: starts tasks 0 … count − 1 in order through `start` (which returns
/// the child's pid), at most options.jobs at a time, and reaps them; for every ended task `classify` sees the
/// outcome first (the kind's own bookkeeping; it returns true to start no further task), then
/// options.progress and options.on_done. On a stop signal no further task starts and the running ones get the
/// signal. If starting a task throws, the running ones are terminated and awaited and the exception
/// propagates.
void schedule(int count, const PoolOptions& options, const std::function<pid_t(int)>& start,
              const std::function<bool(int, const WorkerOutcome&)>& classify, PoolResult& result) {
  const int jobs = std::max(1, options.jobs);
  std::map<pid_t, int> running;  // pid → task
  int next = 0;
  bool forwarded = false;
  bool halted = false;
  try {
    while ((next < count && g_pool_signal == 0 && !halted) || !running.empty()) {
      // 1. Start tasks while there is room and no stop was asked for.
      while (g_pool_signal == 0 && !halted && static_cast<int>(running.size()) < jobs && next < count) {
        running[start(next)] = next;
        ++next;
      }
      // 2. Forward a stop to the running tasks once.
      if (g_pool_signal != 0 && !forwarded) {
        for (const auto& entry : running) {
          ::kill(entry.first, static_cast<int>(g_pool_signal));
        }
        forwarded = true;
      }
      // 3. Reap the ended ones (only our own children: other children of this process are left alone).
      bool reaped = false;
      for (auto it = running.begin(); it != running.end();) {
        int status = 0;
        const pid_t r = ::waitpid(it->first, &status, WNOHANG);
        if (r == 0 || (r < 0 && errno == EINTR)) {
          ++it;
          continue;
        }
        WorkerOutcome outcome;
        if (r > 0 && WIFEXITED(status)) {
          outcome.exit_code = WEXITSTATUS(status);
        }
        if (r > 0 && WIFSIGNALED(status)) {
          outcome.signal = WTERMSIG(status);
        }
        const int k = it->second;
        it = running.erase(it);
        reaped = true;
        halted = classify(k, outcome) || halted;
        report(options, k, outcome);
      }
      if (!reaped && !running.empty()) {
        pause_briefly();
      }
    }
  } catch (...) {
    for (const auto& entry : running) {
      ::kill(entry.first, SIGTERM);
    }
    for (const auto& entry : running) {
      ::waitpid(entry.first, nullptr, 0);
    }
    throw;
  }
  result.stop_signal = static_cast<int>(g_pool_signal);
  for (int k = next; k < count; ++k) {
    result.not_started.push_back(k);
  }
}

fs::path part_path(const fs::path& log) {
  fs::path p = log;
  p += ".part";
  return p;
}

pid_t spawn(const fs::path& exe, const WorkerJob& job) {
  fs::create_directories(job.log.parent_path());
  const std::string log = part_path(job.log).string();
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  std::vector<std::string> words{"iaplan"};
  words.insert(words.end(), job.args.begin(), job.args.end());
  std::vector<char*> argv;
  argv.reserve(words.size() + 1);
  for (auto& w : words) {
    argv.push_back(w.data());
  }
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int rc = ::posix_spawn(&pid, exe.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) {
    throw std::runtime_error("cannot start worker process for job '" + job.id + "': " + std::strerror(rc));
  }
  return pid;
}

}  // namespace

Progress::Progress(int total, bool enabled, std::string unit)
    : total_(total), enabled_(enabled), unit_(std::move(unit)), start_(std::chrono::steady_clock::now()) {}

void Progress::done(bool ok) {
  ok ? ++ok_ : ++failed_;
  const auto now = std::chrono::steady_clock::now();
  const int finished = ok_ + failed_;
  if (!enabled_ || (now - last_ < std::chrono::milliseconds(500) && finished != total_)) {
    return;
  }
  last_ = now;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double rate = elapsed > 0 ? finished / elapsed : 0.0;
  const double eta = rate > 0 ? (total_ - finished) / rate : 0.0;
  std::fprintf(stderr, "\r[iaplan] %d/%d %s (%d ok, %d failed)  %.1f %s/s  ETA %.0f s   ", finished, total_,
               unit_.c_str(), ok_, failed_, rate, unit_.c_str(), eta);
  if (finished == total_) {
    std::fprintf(stderr, "\n");
  }
}

double Progress::elapsed_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

std::string WorkerOutcome::describe() const {
  if (signal != 0) {
    return "killed by signal " + std::to_string(signal);
  }
  return exit_code >= 0 ? "exited with code " + std::to_string(exit_code) : std::string("ended unobserved");
}

std::string job_command_line(const WorkerJob& job) {
  std::string out = "iaplan";
  for (const auto& a : job.args) {
    const bool quote = a.empty() || a.find_first_of(" \t'\"\\$") != std::string::npos;
    out += " " + (quote ? "'" + a + "'" : a);
  }
  return out;
}

PoolResult run_in_workers(int count, const std::function<bool(int)>& run, const PoolOptions& options) {
  PoolResult result;
  StopSignals signals(options.stop_on_signal);
  if (std::min(options.jobs, count) <= 1) {
    // In this process: a stop signal ends the run after the current task.
    int k = 0;
    for (; k < count && g_pool_signal == 0; ++k) {
      WorkerOutcome outcome;
      outcome.exit_code = run(k) ? 0 : kTaskFailedExit;
      report(options, k, outcome);
    }
    result.stop_signal = static_cast<int>(g_pool_signal);
    for (; k < count; ++k) {
      result.not_started.push_back(k);
    }
    return result;
  }
  const auto start = [&](int k) {
    std::fflush(stdout);
    std::fflush(stderr);
    const pid_t pid = ::fork();
    if (pid < 0) {
      throw std::runtime_error(std::string("cannot fork a worker process: ") + std::strerror(errno));
    }
    if (pid == 0) {
      signals.restore();
      int code = kTaskThrewExit;
      try {
        code = run(k) ? 0 : kTaskFailedExit;
      } catch (const std::exception& e) {
        std::fprintf(stderr, "iaplan worker: %s\n", e.what());
      }
      std::fflush(stdout);
      std::fflush(stderr);
      ::_exit(code);
    }
    return pid;
  };
  const auto classify = [&](int k, const WorkerOutcome& o) {
    if (!o.ok() && o.exit_code != kTaskFailedExit) {
      result.lost[k] = "worker process " + o.describe();
    }
    if (o.exit_code == kTaskThrewExit) {  // not the task's own failure (e.g. its output could not be written)
      result.task_errors.push_back(k);
      return true;
    }
    return false;
  };
  schedule(count, options, start, classify, result);
  return result;
}

PoolResult run_in_workers(const std::vector<WorkerJob>& jobs, const PoolOptions& options) {
  // Not the resolved path: /proc/self/exe runs this very binary even if its file was replaced by a rebuild.
  const fs::path exe = "/proc/self/exe";
  PoolResult result;
  StopSignals signals(options.stop_on_signal);
  const auto start = [&](int k) { return spawn(exe, jobs[static_cast<std::size_t>(k)]); };
  const auto classify = [&](int k, const WorkerOutcome& o) {
    const WorkerJob& job = jobs[static_cast<std::size_t>(k)];
    std::error_code ec;
    fs::rename(part_path(job.log), job.log, ec);
    if (o.signal != 0) {
      result.lost[k] = "worker process " + o.describe();
    }
    return false;
  };
  schedule(static_cast<int>(jobs.size()), options, start, classify, result);
  return result;
}

}  // namespace iaplan::runs
