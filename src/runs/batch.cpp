#include "iaplan/runs/batch.hpp"

#include "iaplan/common/error.hpp"
#include "iaplan/common/files.hpp"
#include "iaplan/runs/resume.hpp"
#include "iaplan/runs/worker_pool.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <regex>
#include <stdexcept>

namespace iaplan::runs {
namespace {

namespace fs = std::filesystem;

fs::path part_path(const fs::path& out, const std::string& name) { return out / ".parts" / (name + ".json"); }

std::vector<std::string>& command_words() {
  static std::vector<std::string> words;
  return words;
}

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

std::vector<int> shard_indices(int episodes, int shard_index, int shard_count) {
  std::vector<int> indices;
  for (int i = 0; i < episodes; ++i) {
    if (shard_count == 0 || i % shard_count == shard_index - 1) {
      indices.push_back(i);
    }
  }
  return indices;
}

std::vector<int> batch_indices(const BatchOptions& options) {
  return options.only_episode >= 0 ? std::vector<int>{options.only_episode}
                                   : shard_indices(options.episodes, options.shard_index, options.shard_count);
}

void write_part(const fs::path& out, const data::EpisodeEntry& entry) {
  const nlohmann::json part = {{"index", entry.index},   {"name", entry.name},         {"status", entry.status},
                               {"reason", entry.reason}, {"checksum", entry.checksum}, {"summary", entry.summary}};
  write_file_atomic(part_path(out, entry.name), part.dump());
}

data::Manifest assemble_manifest(const data::RunInfo& info, const std::vector<int>& indices, const fs::path& out,
                                 const std::map<int, std::string>& lost, BatchSummary& summary) {
  data::Manifest manifest;
  manifest.info = info;
  for (std::size_t k = 0; k < indices.size(); ++k) {
    data::EpisodeEntry e;
    e.index = indices[k];
    e.name = episode_name(e.index);
    const fs::path part = part_path(out, e.name);
    if (fs::exists(part)) {
      const auto j = nlohmann::json::parse(read_file(part));
      e.status = j.at("status").get<std::string>();
      e.reason = j.at("reason").get<std::string>();
      e.checksum = j.at("checksum").get<std::string>();
      e.summary = j.at("summary");
    } else {
      e.status = "failed";
      const auto it = lost.find(static_cast<int>(k));
      e.reason = it != lost.end() ? it->second : "no result written";
    }
    (e.status == "ok" ? summary.ok : summary.failed)++;
    manifest.episodes.push_back(std::move(e));
  }
  fs::remove_all(out / ".parts");
  return manifest;
}

std::vector<int> remaining(const std::vector<int>& indices, const std::set<int>& done) {
  std::vector<int> todo;
  for (const int i : indices) {
    if (done.count(i) == 0) {
      todo.push_back(i);
    }
  }
  return todo;
}

void throw_on_task_error(const std::vector<int>& task_errors, const std::string& out) {
  if (!task_errors.empty()) {
    throw std::runtime_error(
        "a worker process could not finish its episode (its message is above); the run "
        "stopped. The finished episodes are kept in '" +
        out + "'. " + resume_hint());
  }
}

BatchSummary run_batch(const data::RunInfo& info, const BatchOptions& options, const BatchWork& work) {
  const fs::path out(options.out_dir);
  const std::vector<int> indices = batch_indices(options);
  const std::set<int> done = prepare_run_dir(out, run_identity(info), indices, options.resume, options.overwrite);
  const std::vector<int> todo = remaining(indices, done);
  if (work.on_ready) {
    work.on_ready(out);
  }
  if (!done.empty()) {
    std::fprintf(stderr, "[iaplan] resuming: %zu of %zu episodes complete and kept, %zu to run\n", done.size(),
                 indices.size(), todo.size());
  }

  Progress progress(static_cast<int>(todo.size()), options.progress, "episodes");
  PoolOptions pool;
  pool.jobs = options.jobs;
  pool.progress = &progress;
  pool.stop_on_signal = true;
  const auto run = [&](int k) { return work.run_episode(todo[static_cast<std::size_t>(k)]); };
  const PoolResult result = run_in_workers(static_cast<int>(todo.size()), run, pool);
  throw_on_task_error(result.task_errors, options.out_dir);

  BatchSummary summary;
  summary.kept = static_cast<int>(done.size());
  summary.total = static_cast<int>(indices.size());
  summary.wall_s = progress.elapsed_s();
  if (result.stop_signal != 0 && (!result.not_started.empty() || !result.lost.empty())) {
    summary.stop_signal = result.stop_signal;
    summary.finished =
        static_cast<int>(done.size()) + progress.ok() + progress.failed() - static_cast<int>(result.lost.size());
    return summary;
  }
  std::map<int, std::string> lost;  // keyed by position in `indices`
  for (const auto& [k, why] : result.lost) {
    const int index = todo[static_cast<std::size_t>(k)];
    lost[static_cast<int>(std::lower_bound(indices.begin(), indices.end(), index) - indices.begin())] = why;
  }
  const data::Manifest manifest = assemble_manifest(info, indices, out, lost, summary);
  write_file_atomic(out / "manifest.json", manifest.to_json());
  finish_run_dir(out);
  return summary;
}

void set_command_line(int argc, char** argv) { command_words().assign(argv + 1, argv + argc); }

std::string resume_hint() {
  std::string line = "iaplan";
  bool has_resume = false;
  for (const std::string& w : command_words()) {
    if (w == "--overwrite") {
      continue;
    }
    has_resume = has_resume || w == "--resume";
    const bool quote = w.empty() || w.find_first_of(" \t'\"\\$;&|<>()*?") != std::string::npos;
    line += " " + (quote ? "'" + w + "'" : w);
  }
  return "Resume with:\n  " + line + (has_resume ? "" : " --resume");
}

}  // namespace iaplan::runs
