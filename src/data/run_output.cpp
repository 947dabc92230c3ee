#include "iaplan/data/run_output.hpp"

#include "iaplan/common/error.hpp"
#include "iaplan/common/files.hpp"
#include "iaplan/common/json_read.hpp"

#include <algorithm>
#include <limits>
#include <map>
#include <set>

namespace iaplan::data {

namespace fs = std::filesystem;

std::filesystem::path episode_csv_path(const fs::path& run_dir, const std::string& name) {
  return run_dir / "episodes" / (name + ".csv");
}

std::string Manifest::to_json() const {
  nlohmann::json j;
  j["format"] = "iaplan-run";
  j["version"] = 1;
  j["command"] = info.command;
  j["config_hash"] = info.config_hash;
  j["scenario"] = info.scenario;
  j["mode"] = info.mode;
  if (!info.policy.empty()) {
    j["policy"] = info.policy;
  }
  j["sumo_version"] = info.sumo_version;
  j["seed"] = info.seed;
  j["episodes_requested"] = info.episodes_requested;
  if (info.shard_count > 0) {
    j["shard"] = {{"index", info.shard_index}, {"count", info.shard_count}};
  }
  int ok = 0;
  nlohmann::json list = nlohmann::json::array();
  for (const auto& e : episodes) {
    ok += e.status == "ok" ? 1 : 0;
    nlohmann::json je = {{"index", e.index}, {"name", e.name}, {"status", e.status}, {"checksum", e.checksum}};
    if (!e.reason.empty()) {
      je["reason"] = e.reason;
    }
    je["summary"] = e.summary;
    list.push_back(je);
  }
  j["episodes_ok"] = ok;
  j["episodes_failed"] = static_cast<int>(episodes.size()) - ok;
  j["episodes"] = list;
  return j.dump(1) + "\n";
}

Manifest Manifest::read(const fs::path& run_dir) {
  const fs::path path = run_dir / "manifest.json";
  if (!fs::exists(path)) {
    throw InputError("'" + run_dir.string() + "' is not a run directory: no manifest.json");
  }
  return parse(read_file(path), path.string());
}

namespace {

/// Episode names become file names (episodes/<name>.csv): letters, digits, '_', '-', '.', not starting with
/// '.', so that a manifest cannot point outside its run directory.
bool is_episode_name(const std::string& name) {
  if (name.empty() || name.size() > 200 || name.front() == '.') {
    return false;
  }
  return std::all_of(name.begin(), name.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-' ||
           c == '.';
  });
}

}  // namespace

Manifest Manifest::parse(const std::string& text, const std::string& name) {
  namespace jr = json_read;
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(name + ": not valid JSON (" + std::string(e.what()) + ")");
  }
  jr::object(j, name);
  const std::string format = jr::string_or(j, "format", name, "");
  if (format != "iaplan-run") {
    throw InputError(name + ": not an iaplan run manifest (format '" + format + "', expected 'iaplan-run')");
  }
  constexpr std::int64_t kMaxInt = std::numeric_limits<int>::max();
  Manifest m;
  m.info.command = jr::string_or(j, "command", name, "");
  m.info.config_hash = jr::string(j, "config_hash", name);
  m.info.scenario = jr::string(j, "scenario", name);
  m.info.mode = jr::string(j, "mode", name);
  m.info.policy = jr::string_or(j, "policy", name, "");
  m.info.sumo_version = jr::string(j, "sumo_version", name);
  m.info.seed = jr::unsigned_integer(j, "seed", name);
  m.info.episodes_requested = static_cast<int>(jr::integer(j, "episodes_requested", name, 0, kMaxInt));
  if (j.contains("shard")) {
    const std::string where = name + ": shard";
    m.info.shard_count = static_cast<int>(jr::integer(j["shard"], "count", where, 1, kMaxInt));
    m.info.shard_index = static_cast<int>(jr::integer(j["shard"], "index", where, 1, m.info.shard_count));
  }
  const nlohmann::json& list = jr::array(j, "episodes", name);
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string where = name + ": episodes[" + std::to_string(i) + "]";
    const nlohmann::json& je = list[i];
    EpisodeEntry e;
    e.index = static_cast<int>(jr::integer(je, "index", where, 0, kMaxInt));
    e.name = jr::string(je, "name", where);
    if (!is_episode_name(e.name)) {
      throw InputError(where + ": key 'name': '" + e.name +
                       "' is not an episode name (letters, digits, '_', '-', '.'; not starting with '.')");
    }
    e.status = jr::string(je, "status", where);
    if (e.status != "ok" && e.status != "failed") {
      throw InputError(where + ": key 'status': expected \"ok\" or \"failed\", found \"" + e.status + "\"");
    }
    e.reason = jr::string_or(je, "reason", where, "");
    e.checksum = jr::string(je, "checksum", where);
    if (je.contains("summary")) {
      e.summary = jr::object(je["summary"], where + ": summary");
    }
    m.episodes.push_back(std::move(e));
  }
  return m;
}

void merge_runs(const std::vector<fs::path>& inputs, const fs::path& out) {
  if (inputs.empty()) {
    throw InputError("merge: no input directories given");
  }
  std::vector<Manifest> manifests;
  for (const auto& dir : inputs) {
    manifests.push_back(Manifest::read(dir));
  }
  const RunInfo& first = manifests.front().info;
  std::set<int> shards_seen;
  std::map<int, std::pair<EpisodeEntry, fs::path>> episodes;
  for (std::size_t i = 0; i < manifests.size(); ++i) {
    const RunInfo& info = manifests[i].info;
    const std::string dir = inputs[i].string();
    auto mismatch = [&](const std::string& what, const std::string& a, const std::string& b) {
      throw InputError("merge: '" + dir + "' has " + what + " '" + b + "' but '" + inputs.front().string() + "' has '" +
                       a + "': shards must come from the same run");
    };
    if (info.config_hash != first.config_hash) mismatch("config hash", first.config_hash, info.config_hash);
    if (info.seed != first.seed) mismatch("seed", std::to_string(first.seed), std::to_string(info.seed));
    if (info.scenario != first.scenario) mismatch("scenario", first.scenario, info.scenario);
    if (info.mode != first.mode) mismatch("mode", first.mode, info.mode);
    if (info.policy != first.policy) mismatch("policy", first.policy, info.policy);
    if (info.sumo_version != first.sumo_version) mismatch("SUMO version", first.sumo_version, info.sumo_version);
    if (info.episodes_requested != first.episodes_requested) {
      mismatch("episode count", std::to_string(first.episodes_requested), std::to_string(info.episodes_requested));
    }
    if (info.shard_count != first.shard_count) {
      mismatch("shard count", std::to_string(first.shard_count), std::to_string(info.shard_count));
    }
    if (info.shard_count > 0 && !shards_seen.insert(info.shard_index).second) {
      throw InputError("merge: shard " + std::to_string(info.shard_index) + "/" + std::to_string(info.shard_count) +
                       " given twice (again in '" + dir + "')");
    }
    for (const auto& e : manifests[i].episodes) {
      if (episodes.count(e.index) != 0) {
        throw InputError("merge: episode " + e.name + " appears in '" + episodes.at(e.index).second.string() +
                         "' and in '" + dir + "': shards overlap");
      }
      episodes.emplace(e.index, std::make_pair(e, inputs[i]));
    }
  }
  if (first.shard_count > 0) {
    std::string missing;
    for (int s = 1; s <= first.shard_count; ++s) {
      if (shards_seen.count(s) == 0) {
        missing += (missing.empty() ? "" : ", ") + std::to_string(s) + "/" + std::to_string(first.shard_count);
      }
    }
    if (!missing.empty()) {
      throw InputError("merge: missing shard(s) " + missing);
    }
  }
  Manifest merged;
  merged.info = first;
  merged.info.shard_index = 0;
  merged.info.shard_count = 0;
  const std::string road = read_file(inputs.front() / "road.json");
  for (const auto& [index, entry] : episodes) {
    const auto& [e, dir] = entry;
    const fs::path src = episode_csv_path(dir, e.name);
    if (fs::exists(src)) {
      write_file_atomic(episode_csv_path(out, e.name), read_file(src));
    }
    const fs::path predictions = dir / "predictions" / (e.name + ".csv");
    if (fs::exists(predictions)) {
      write_file_atomic(out / "predictions" / (e.name + ".csv"), read_file(predictions));
    }
    const fs::path timing = dir / "timing" / (e.name + ".json");
    if (fs::exists(timing)) {
      write_file_atomic(out / "timing" / (e.name + ".json"), read_file(timing));
    }
    const fs::path fcd = dir / "fcd" / (e.name + ".xml");
    if (fs::exists(fcd)) {
      write_file_atomic(out / "fcd" / (e.name + ".xml"), read_file(fcd));
    }
    merged.episodes.push_back(e);
  }
  write_file_atomic(out / "road.json", road);
  write_file_atomic(out / "manifest.json", merged.to_json());
}

}  // namespace iaplan::data
