#include "app/worker_pool.hpp"

#include <cerrno>
#include <csignal>
#include <cstring>
#include <fcntl.h>
#include <map>
#include <spawn.h>
#include <stdexcept>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

namespace iaplan::app {
namespace {

namespace fs = std::filesystem;

volatile std::sig_atomic_t g_pool_signal = 0;

extern "C" void on_pool_signal(int signo) { g_pool_signal = signo; }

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
  for (auto& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int rc = ::posix_spawn(&pid, exe.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) {
    throw std::runtime_error("cannot start worker process for job '" + job.id + "': " + std::strerror(rc));
  }
  return pid;
}

void pause_briefly() {
  timespec t{0, 50000000L};  // 50 ms; a signal ends it early
  ::nanosleep(&t, nullptr);
}

}  // namespace

std::string job_command_line(const WorkerJob& job) {
  std::string out = "iaplan";
  for (const auto& a : job.args) {
    const bool quote = a.empty() || a.find_first_of(" \t'\"\\$") != std::string::npos;
    out += " " + (quote ? "'" + a + "'" : a);
  }
  return out;
}

WorkerPoolResult run_worker_jobs(const std::vector<WorkerJob>& jobs, int parallel,
                                 const std::function<void(const WorkerJob&, const WorkerOutcome&)>& on_done) {
  // Not the resolved path: /proc/self/exe runs this very binary even if its file was replaced by a rebuild.
  const fs::path exe = "/proc/self/exe";
  struct sigaction action {
  }, old_int{}, old_term{};
  action.sa_handler = on_pool_signal;
  sigemptyset(&action.sa_mask);
  g_pool_signal = 0;
  sigaction(SIGINT, &action, &old_int);
  sigaction(SIGTERM, &action, &old_term);

  std::map<pid_t, std::size_t> running;
  std::size_t next = 0;
  bool forwarded = false;
  WorkerPoolResult result;
  try {
    while (next < jobs.size() || !running.empty()) {
      // 1. Start jobs while there is room and no stop was asked for.
      while (g_pool_signal == 0 && static_cast<int>(running.size()) < std::max(parallel, 1) && next < jobs.size()) {
        running[spawn(exe, jobs[next])] = next;
        ++next;
      }
      // 2. Forward a stop to the running jobs once (they checkpoint and exit).
      if (g_pool_signal != 0 && !forwarded) {
        for (const auto& [pid, index] : running) ::kill(pid, static_cast<int>(g_pool_signal));
        forwarded = true;
      }
      // 3. Reap finished jobs.
      int status = 0;
      const pid_t pid = ::waitpid(-1, &status, WNOHANG);
      if (pid == 0 || (pid < 0 && errno == EINTR)) {
        pause_briefly();
        continue;
      }
      if (pid < 0) break;  // no children left
      const auto it = running.find(pid);
      if (it == running.end()) continue;
      const WorkerJob& job = jobs[it->second];
      running.erase(it);
      std::error_code ec;
      fs::rename(part_path(job.log), job.log, ec);
      WorkerOutcome outcome;
      if (WIFEXITED(status)) outcome.exit_code = WEXITSTATUS(status);
      if (WIFSIGNALED(status)) outcome.signal = WTERMSIG(status);
      if (on_done) on_done(job, outcome);
    }
  } catch (...) {
    for (const auto& [pid, index] : running) ::kill(pid, SIGTERM);
    for (const auto& [pid, index] : running) ::waitpid(pid, nullptr, 0);
    sigaction(SIGINT, &old_int, nullptr);
    sigaction(SIGTERM, &old_term, nullptr);
    throw;
  }
  sigaction(SIGINT, &old_int, nullptr);
  sigaction(SIGTERM, &old_term, nullptr);
  result.stop_signal = static_cast<int>(g_pool_signal);
  for (std::size_t i = next; i < jobs.size(); ++i) result.not_started.push_back(jobs[i].id);
  return result;
}

}  // namespace iaplan::app
