#include "iaplan/runs/resume.hpp"

#include "iaplan/common/error.hpp"
#include "iaplan/common/files.hpp"

#include <csignal>
#include <cstdio>
#include <regex>
#include <system_error>

namespace iaplan::runs {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

fs::path progress_path(const fs::path& out) { return out / "progress.json"; }

}  // namespace

json read_progress(const fs::path& out) {
  const fs::path file = progress_path(out);
  const json j = json::parse(read_file(file), nullptr, false);
  if (!j.is_object() || j.value("format", "") != "iaplan-progress" || !j.contains("run") || !j["run"].is_object()) {
    throw InputError(file.string() +
                     ": not an iaplan progress record (expected a JSON object with format 'iaplan-progress' and "
                     "key 'run'); remove the directory or pass --overwrite");
  }
  return j["run"];
}

void write_progress(const fs::path& out, const json& identity) {
  fs::create_directories(out);
  const json j = {{"format", "iaplan-progress"},
                  {"note", "an unfinished run: .parts/ holds its finished episodes; continue it with --resume"},
                  {"run", identity}};
  write_file_atomic(progress_path(out), j.dump(1) + "\n");
}

namespace {

/// Whether the episode log of a finished episode is there and has the checksum its record names.
bool episode_log_intact(const fs::path& out, const std::string& name, const std::string& checksum) {
  const fs::path csv = data::episode_csv_path(out, name);
  std::error_code ec;
  return fs::is_regular_file(csv, ec) && fnv1a_hex(read_file(csv)) == checksum;
}

/// Whether the part record of a finished episode is well formed and (for an ok episode) its log intact.
bool part_intact(const fs::path& out, const fs::path& part, const std::string& name) {
  const json j = json::parse(read_file(part), nullptr, false);
  if (!j.is_object() || !j.contains("status") || !j["status"].is_string() || !j.contains("checksum") ||
      !j["checksum"].is_string() || j.value("name", "") != name) {
    return false;
  }
  return j["status"] != "ok" || episode_log_intact(out, name, j["checksum"].get<std::string>());
}

}  // namespace

json run_identity(const data::RunInfo& info) {
  return {{"command", info.command},
          {"config_hash", info.config_hash},
          {"scenario", info.scenario},
          {"mode", info.mode},
          {"policy", info.policy},
          {"sumo_version", info.sumo_version},
          {"seed", info.seed},
          {"episodes_requested", info.episodes_requested},
          {"shard", info.shard_count > 0 ? std::to_string(info.shard_index) + "/" + std::to_string(info.shard_count)
                                         : std::string("none")}};
}

void check_same_run(const json& expected, const json& found, const fs::path& file, const std::string& what) {
  std::string differences;
  for (const auto& [key, value] : expected.items()) {
    const json there = found.contains(key) ? found[key] : json(nullptr);
    if (there != value) {
      differences += "\n  " + key + ": " + there.dump() + " there, " + value.dump() + " in this run";
    }
  }
  if (!differences.empty()) {
    throw InputError(what + ": '" + file.parent_path().string() + "' holds a different run (" + file.string() +
                     "):" + differences + "\nchoose another --out, or pass --overwrite to replace it");
  }
}

bool has_progress(const fs::path& out) { return fs::exists(progress_path(out)); }

std::set<int> prepare_run_dir(const fs::path& out, const json& identity, const std::vector<int>& indices, bool resume,
                              bool overwrite) {
  const fs::path manifest = out / "manifest.json";
  const fs::path progress = progress_path(out);
  const fs::path parts = out / ".parts";
  const bool has_manifest = fs::exists(manifest);
  const bool has_record = fs::exists(progress);
  if (!resume || (!has_manifest && !has_record)) {
    if (!overwrite && has_manifest) {
      throw InputError("output directory '" + out.string() +
                       "' already holds a run (manifest.json); choose another --out, pass --resume to redo its "
                       "failed episodes, or --overwrite to replace it");
    }
    if (!overwrite && has_record) {
      throw InputError("output directory '" + out.string() +
                       "' holds an interrupted run (progress.json): pass --resume to continue it, or --overwrite "
                       "to start again");
    }
    fs::create_directories(out);
    fs::remove_all(parts);
    fs::create_directories(parts);
    write_progress(out, identity);
    return {};
  }
  // Resume: the same run, or nothing.
  if (has_record) {
    check_same_run(identity, read_progress(out), progress, "--resume");
  } else {
    check_same_run(identity, run_identity(data::Manifest::read(out).info), manifest, "--resume");
  }
  fs::create_directories(parts);
  if (has_manifest) {  // a finished run: its ok episodes are kept, its failed ones redone
    for (const data::EpisodeEntry& e : data::Manifest::read(out).episodes) {
      const fs::path part = parts / (e.name + ".json");
      if (e.status == "ok" && !fs::exists(part) && episode_log_intact(out, e.name, e.checksum)) {
        const json j = {{"index", e.index},   {"name", e.name},         {"status", e.status},
                        {"reason", e.reason}, {"checksum", e.checksum}, {"summary", e.summary}};
        write_file_atomic(part, j.dump());
      }
    }
  }
  std::set<int> done;
  for (const int index : indices) {
    const std::string name = episode_name(index);
    const fs::path part = parts / (name + ".json");
    if (!fs::exists(part)) {
      continue;
    }
    if (!part_intact(out, part, name)) {
      fs::remove(part);  // its log is missing or changed: redo it
    } else {
      done.insert(index);
    }
  }
  write_progress(out, identity);
  return done;
}

void finish_run_dir(const fs::path& out) {
  static const std::regex temporary(R"(.*\.tmp(\.[0-9]+)?$)");
  std::error_code ec;
  fs::remove(progress_path(out), ec);
  for (const char* sub : {"episodes", "predictions", "fcd"}) {
    const fs::path dir = out / sub;
    if (!fs::is_directory(dir, ec)) {
      continue;
    }
    for (const auto& entry : fs::directory_iterator(dir, ec)) {
      if (entry.is_regular_file(ec) && std::regex_match(entry.path().filename().string(), temporary)) {
        fs::remove(entry.path(), ec);
      }
    }
  }
}

std::string signal_name(int signo) {
  if (signo == SIGINT) {
    return "SIGINT";
  }
  if (signo == SIGTERM) {
    return "SIGTERM";
  }
  return "signal " + std::to_string(signo);
}

std::string episode_name(int index) {
  char name[32];
  std::snprintf(name, sizeof name, "ep%06d", index);
  return name;
}

}  // namespace iaplan::runs
