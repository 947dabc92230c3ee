#include "app/worker_pool.hpp"

#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <set>
#include <stdexcept>
#include <vector>

namespace iaplan::app {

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

std::map<int, std::string> run_in_workers(int count, int jobs, const std::function<bool(int)>& run,
                                          Progress& progress) {
  std::map<int, std::string> lost;
  jobs = std::max(1, std::min(jobs, count));
  if (jobs <= 1) {
    for (int k = 0; k < count; ++k) {
      progress.done(run(k));
    }
    return lost;
  }
  struct Worker {
    pid_t pid;
    int fd;
    std::set<int> pending;
    std::string buffer;
  };
  std::vector<Worker> workers;
  std::fflush(stdout);
  std::fflush(stderr);
  for (int w = 0; w < jobs; ++w) {
    std::set<int> mine;
    for (int k = w; k < count; k += jobs) {
      mine.insert(k);
    }
    int fds[2];
    if (::pipe(fds) != 0) {
      throw std::runtime_error("cannot create a pipe for worker processes");
    }
    const pid_t pid = ::fork();
    if (pid < 0) {
      throw std::runtime_error("cannot fork a worker process");
    }
    if (pid == 0) {
      ::close(fds[0]);
      int code = 0;
      try {
        for (int k : mine) {
          const bool ok = run(k);
          const std::string line = std::to_string(k) + (ok ? " ok\n" : " failed\n");
          if (::write(fds[1], line.data(), line.size()) < 0) {
            code = 3;
          }
        }
      } catch (const std::exception& e) {
        std::fprintf(stderr, "iaplan worker: %s\n", e.what());
        code = 4;
      }
      ::close(fds[1]);
      ::_exit(code);
    }
    ::close(fds[1]);
    workers.push_back({pid, fds[0], mine, {}});
  }
  std::vector<pollfd> polls;
  for (const auto& w : workers) {
    polls.push_back({w.fd, POLLIN, 0});
  }
  int open = static_cast<int>(workers.size());
  while (open > 0) {
    if (::poll(polls.data(), polls.size(), 1000) < 0) {
      continue;
    }
    for (std::size_t i = 0; i < polls.size(); ++i) {
      if (polls[i].fd < 0 || (polls[i].revents & (POLLIN | POLLHUP)) == 0) {
        continue;
      }
      char buf[4096];
      const ssize_t n = ::read(polls[i].fd, buf, sizeof buf);
      if (n <= 0) {
        ::close(polls[i].fd);
        polls[i].fd = -1;
        --open;
        continue;
      }
      workers[i].buffer.append(buf, static_cast<std::size_t>(n));
      std::size_t pos;
      while ((pos = workers[i].buffer.find('\n')) != std::string::npos) {
        const std::string line = workers[i].buffer.substr(0, pos);
        workers[i].buffer.erase(0, pos + 1);
        workers[i].pending.erase(std::stoi(line));
        progress.done(line.find("ok") != std::string::npos);
      }
    }
  }
  for (const auto& w : workers) {
    int status = 0;
    ::waitpid(w.pid, &status, 0);
    const bool clean = WIFEXITED(status) && WEXITSTATUS(status) == 0;
    for (int k : w.pending) {
      lost[k] = clean
                    ? "worker ended without reporting this task"
                    : (WIFSIGNALED(status) ? "worker process killed by signal " + std::to_string(WTERMSIG(status))
                                           : "worker process exited with code " + std::to_string(WEXITSTATUS(status)));
      progress.done(false);
    }
  }
  return lost;
}

}  // namespace iaplan::app
