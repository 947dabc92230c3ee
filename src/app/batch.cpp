#include "app/batch.hpp"

#include "iaplan/common/error.hpp"
#include "iaplan/common/files.hpp"
#include "iaplan/data/episode_csv.hpp"
#include "iaplan/data/run_output.hpp"
#include "iaplan/sim/episode.hpp"

#include <nlohmann/json.hpp>

#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <regex>
#include <set>

namespace iaplan::app {
namespace {

namespace fs = std::filesystem;

nlohmann::json summarize(const sim::EpisodeResult& r) {
  nlohmann::json s;
  s["kind"] = r.spec.kind;
  s["ego_lane"] = r.spec.ego_lane;
  s["ego_target_lane"] = r.spec.ego_target_lane;
  s["target_lane"] = r.spec.target_lane;
  s["target_target_lane"] = r.spec.target_target_lane;
  s["sumo_seed"] = r.spec.sumo_seed;
  s["rows"] = r.rows.size();
  s["simulated_s"] = std::round(r.simulated_s * 100.0) / 100.0;
  s["collisions"] = r.collisions.size();
  nlohmann::json events = nlohmann::json::array();
  for (const auto& c : r.collisions) {
    events.push_back({{"time_s", std::round(c.time_s * 100.0) / 100.0},
                      {"vehicles", {c.first, c.second}},
                      {"seen_by_boxes", c.seen_by_boxes},
                      {"seen_by_sumo", c.seen_by_sumo}});
  }
  s["collision_events"] = events;
  s["min_distance_m"] = std::round(r.min_distance_m * 1000.0) / 1000.0;
  s["ego_lane_change_done"] = r.ego_lane_change_done;
  s["target_lane_change_done"] = r.target_lane_change_done;
  s["target_lane_change_time_s"] = r.target_lane_change_time_s;
  s["max_av_pose_error_m"] = std::round(r.max_av_pose_error_m * 1e6) / 1e6;
  s["fallbacks"] = r.fallbacks;
  return s;
}

fs::path part_path(const fs::path& out, const std::string& name) { return out / ".parts" / (name + ".json"); }

/// Runs one episode and writes its CSV and its manifest entry (as a part file). Never throws for an
/// episode failure; returns false when the episode failed.
bool run_and_write(const AppConfig& config, int index, const fs::path& out) {
  std::string fcd;
  char name[32];
  std::snprintf(name, sizeof name, "ep%06d", index);
  if (config.sim.scenario.fcd_output) {
    fs::create_directories(out / "fcd");
    fcd = (out / "fcd" / (std::string(name) + ".xml.tmp")).string();
  }
  sim::EpisodeResult r;
  try {
    r = sim::run_episode(config.sim, index, nullptr, fcd);
  } catch (const std::exception& e) {
    r.status = sim::EpisodeStatus::kFailed;
    r.reason = e.what();
    r.spec.name = name;
  }
  data::EpisodeEntry entry;
  entry.index = index;
  entry.name = name;
  entry.status = r.status == sim::EpisodeStatus::kOk ? "ok" : "failed";
  entry.reason = r.reason;
  const std::string csv = data::episode_csv(r.rows);
  entry.checksum = fnv1a_hex(csv);
  entry.summary = summarize(r);
  write_file_atomic(data::episode_csv_path(out, name), csv);
  if (!fcd.empty() && fs::exists(fcd)) {
    fs::rename(fcd, out / "fcd" / (std::string(name) + ".xml"));
  }
  nlohmann::json part = {{"index", entry.index},   {"name", entry.name},         {"status", entry.status},
                         {"reason", entry.reason}, {"checksum", entry.checksum}, {"summary", entry.summary}};
  write_file_atomic(part_path(out, name), part.dump());
  return entry.status == "ok";
}

class Progress {
 public:
  Progress(int total, bool enabled) : total_(total), enabled_(enabled), start_(std::chrono::steady_clock::now()) {}
  void done(bool ok) {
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
    std::fprintf(stderr, "\r[iaplan] %d/%d episodes (%d ok, %d failed)  %.1f episodes/s  ETA %.0f s   ", finished,
                 total_, ok_, failed_, rate, eta);
    if (finished == total_) {
      std::fprintf(stderr, "\n");
    }
  }
  double elapsed_s() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count(); }
  int ok_ = 0;
  int failed_ = 0;

 private:
  int total_;
  bool enabled_;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_{};
};

}  // namespace

void parse_shard(const std::string& text, int& index, int& count) {
  static const std::regex pattern(R"(^([0-9]{1,6})/([0-9]{1,6})$)");
  std::smatch m;
  if (!std::regex_match(text, m, pattern)) {
    throw InputError("--shard '" + text + "': expected i/N with 1 <= i <= N, e.g. --shard 2/8");
  }
  index = std::stoi(m[1]);
  count = std::stoi(m[2]);
  if (count < 1 || index < 1 || index > count) {
    throw InputError("--shard '" + text + "': expected i/N with 1 <= i <= N (shards are numbered from 1)");
  }
}

BatchSummary run_batch(const AppConfig& config, const BatchOptions& options) {
  const fs::path out(options.out_dir);
  if (fs::exists(out / "manifest.json") && !options.overwrite) {
    throw InputError("output directory '" + out.string() +
                     "' already holds a run (manifest.json); choose another --out or pass --overwrite");
  }
  // Validate the scenario once, in this process, before any worker starts (clear error, exit 2).
  const RoadGeometry road = sim::load_road(config.sim);

  std::vector<int> indices;
  for (int i = 0; i < options.episodes; ++i) {
    if (options.shard_count == 0 || i % options.shard_count == options.shard_index - 1) {
      indices.push_back(i);
    }
  }
  fs::create_directories(out / "episodes");
  fs::remove_all(out / ".parts");
  fs::create_directories(out / ".parts");
  write_file_atomic(out / "road.json", road.to_json());

  Progress progress(static_cast<int>(indices.size()), options.progress);
  const int jobs = std::max(1, std::min<int>(options.jobs, static_cast<int>(indices.size())));
  std::map<int, std::string> worker_failure;  // episode index → reason, for episodes a crashed worker lost
  if (jobs <= 1) {
    for (int index : indices) {
      progress.done(run_and_write(config, index, out));
    }
  } else {
    struct Worker {
      pid_t pid;
      int fd;
      std::vector<int> episodes;
      std::string buffer;
    };
    std::vector<Worker> workers;
    std::fflush(stdout);
    std::fflush(stderr);
    for (int w = 0; w < jobs; ++w) {
      std::vector<int> mine;
      for (std::size_t k = static_cast<std::size_t>(w); k < indices.size(); k += static_cast<std::size_t>(jobs)) {
        mine.push_back(indices[k]);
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
          for (int index : mine) {
            const bool ok = run_and_write(config, index, out);
            const std::string line = std::to_string(index) + (ok ? " ok\n" : " failed\n");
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
    std::map<pid_t, std::set<int>> pending;
    for (const auto& w : workers) {
      pending[w.pid] = std::set<int>(w.episodes.begin(), w.episodes.end());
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
          const int index = std::stoi(line);
          pending[workers[i].pid].erase(index);
          progress.done(line.find("ok") != std::string::npos);
        }
      }
    }
    for (const auto& w : workers) {
      int status = 0;
      ::waitpid(w.pid, &status, 0);
      const bool clean = WIFEXITED(status) && WEXITSTATUS(status) == 0;
      for (int index : pending[w.pid]) {
        worker_failure[index] =
            clean ? "worker ended without reporting this episode"
                  : (WIFSIGNALED(status) ? "worker process killed by signal " + std::to_string(WTERMSIG(status))
                                         : "worker process exited with code " + std::to_string(WEXITSTATUS(status)));
        progress.done(false);
      }
    }
  }

  // Assemble the manifest from the part files, in episode order.
  data::Manifest manifest;
  manifest.info.command = options.command;
  manifest.info.config_hash = config.config_hash;
  manifest.info.scenario = fs::path(config.sim.scenario.sumocfg).filename().string();
  manifest.info.mode = config.sim.encounter.mode;
  manifest.info.sumo_version = sim::sumo_version();
  manifest.info.seed = config.sim.seed;
  manifest.info.episodes_requested = options.episodes;
  manifest.info.shard_index = options.shard_index;
  manifest.info.shard_count = options.shard_count;
  BatchSummary summary;
  for (int index : indices) {
    char name[32];
    std::snprintf(name, sizeof name, "ep%06d", index);
    data::EpisodeEntry e;
    e.index = index;
    e.name = name;
    const fs::path part = part_path(out, name);
    if (fs::exists(part)) {
      const auto j = nlohmann::json::parse(read_file(part));
      e.status = j.at("status").get<std::string>();
      e.reason = j.at("reason").get<std::string>();
      e.checksum = j.at("checksum").get<std::string>();
      e.summary = j.at("summary");
    } else {
      e.status = "failed";
      e.reason = worker_failure.count(index) ? worker_failure[index] : "no result written";
    }
    (e.status == "ok" ? summary.ok : summary.failed)++;
    manifest.episodes.push_back(std::move(e));
  }
  write_file_atomic(out / "manifest.json", manifest.to_json());
  fs::remove_all(out / ".parts");
  summary.wall_s = progress.elapsed_s();
  return summary;
}

}  // namespace iaplan::app
