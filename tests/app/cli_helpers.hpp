#pragma once
// Running the iaplan binary from tests: exit code and combined output.

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <chrono>
#include <csignal>
#include <fcntl.h>
#include <thread>
#include <unistd.h>
#include <vector>

namespace iaplan::test {

struct CommandResult {
  int exit_code = -1;
  std::string output;
};

inline CommandResult run_iaplan(const std::string& args) {
  const std::string cmd = std::string(IAPLAN_BINARY) + " " + args + " 2>&1";
  CommandResult r;
  FILE* pipe = ::popen(cmd.c_str(), "r");
  if (pipe == nullptr) {
    return r;
  }
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, pipe)) > 0) {
    r.output.append(buf, n);
  }
  const int status = ::pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

/// A fresh scratch directory per test, removed afterwards.
class ScratchDir {
 public:
  ScratchDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = std::filesystem::temp_directory_path() / ("iaplan_test_" + std::string(info->test_suite_name()) + "_" +
                                                      info->name() + "_" + std::to_string(::getpid()));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~ScratchDir() { std::filesystem::remove_all(path_); }
  std::string operator/(const std::string& name) const { return (path_ / name).string(); }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

inline void write_text(const std::filesystem::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
}

/// Whether a run's file is a wall-time report (timing/<episode>.json, timing.csv): machine-dependent by design,
/// the only outputs equal runs may differ in.
inline bool is_timing_report(const std::string& relative) {
  return relative == "timing.csv" || relative.rfind("timing/", 0) == 0 ||
         relative.find("/timing/") != std::string::npos;
}

/// Relative path → contents of every file below `dir` except the wall-time reports.
inline std::map<std::string, std::string> tree(const std::filesystem::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir)) {
    const std::string name = std::filesystem::relative(e.path(), dir).string();
    if (e.is_regular_file() && !is_timing_report(name)) {
      out[name] = slurp(e.path());
    }
  }
  return out;
}

inline std::vector<std::string> words(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  std::string w;
  while (in >> w) {
    out.push_back(w);
  }
  return out;
}

/// iaplan started as a job-control shell starts a foreground job: in a process group of its own, SIGINT and
/// SIGTERM at their defaults (a background job of a non-interactive shell would ignore SIGINT), output to
/// `log`.
inline pid_t start_iaplan(const std::string& args, const std::filesystem::path& log) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::setpgid(0, 0);
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, STDOUT_FILENO);
    ::dup2(fd, STDERR_FILENO);
    std::vector<std::string> w = words(args);
    std::vector<char*> argv{const_cast<char*>(IAPLAN_BINARY)};
    for (auto& x : w) {
      argv.push_back(x.data());
    }
    argv.push_back(nullptr);
    ::execv(IAPLAN_BINARY, argv.data());
    ::_exit(127);
  }
  ::setpgid(pid, pid);
  return pid;
}

inline int wait_exit_code(pid_t pid) {
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 1000 + WTERMSIG(status);
}

/// Files (recursively) below `dir` whose path contains `part`.
inline int count_files(const std::filesystem::path& dir, const std::string& part) {
  int n = 0;
  std::error_code ec;
  for (auto it = std::filesystem::recursive_directory_iterator(dir, ec);
       !ec && it != std::filesystem::recursive_directory_iterator(); it.increment(ec)) {
    n += it->is_regular_file(ec) && it->path().string().find(part) != std::string::npos ? 1 : 0;
  }
  return n;
}

/// Waits until at least `n` episodes have finished in `dir` (their part files), or 60 s.
inline void await_parts(const std::filesystem::path& dir, int n) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (count_files(dir, "/.parts/") < n && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

}  // namespace iaplan::test
