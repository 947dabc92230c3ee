#pragma once
// Interrupt and resume of batch runs (generate, experiment). While a run directory is being filled it holds
//   OUT/progress.json        which run it is (the keys a resumed run must share with it, RunInfo)
//   OUT/.parts/<episode>.json one per finished episode, written atomically after the episode's own files
// and only when every episode has run, OUT/manifest.json (and progress.json is removed). So after any stop —
// Ctrl-C, SIGTERM, a SIGKILLed parent, a full disk — the directory says which episodes are complete, and
// `--resume` keeps those whose episode log still matches its checksum and redoes the rest.

#include "iaplan/data/run_output.hpp"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <set>
#include <string>
#include <vector>

namespace iaplan::runs {

/// The keys of a run that a resumed run must share with it.
nlohmann::json run_identity(const data::RunInfo& info);

/// Refuses (InputError) an identity `found` in `file` that differs from `expected`, naming every differing key
/// with both values.
void check_same_run(const nlohmann::json& expected, const nlohmann::json& found, const std::filesystem::path& file,
                    const std::string& what);

/// Readies run directory `out` for the episodes `indices` of the run `identity` and returns those already
/// complete. Fresh (resume false): refuses a directory holding a finished or an interrupted run unless
/// `overwrite`, and starts with no part files. Resume: refuses a different run (check_same_run); keeps the
/// part files (and the ok episodes of a finished manifest) whose episode log matches its checksum, removes
/// the others so they are redone. Writes OUT/progress.json.
std::set<int> prepare_run_dir(const std::filesystem::path& out, const nlohmann::json& identity,
                              const std::vector<int>& indices, bool resume, bool overwrite);

/// After OUT/manifest.json is written: removes OUT/progress.json and the temporary files that killed workers
/// left behind (never a file under a final name).
void finish_run_dir(const std::filesystem::path& out);

/// Whether `out` holds an unfinished run (progress.json).
bool has_progress(const std::filesystem::path& out);

/// The run identity recorded in OUT/progress.json; InputError naming the file if it is not one.
nlohmann::json read_progress(const std::filesystem::path& out);

/// Records (atomically) that OUT holds the unfinished run `identity`.
void write_progress(const std::filesystem::path& out, const nlohmann::json& identity);

/// "SIGINT", "SIGTERM" or "signal N".
std::string signal_name(int signo);

/// The name of episode `index`'s files in a run directory: ep000042.
std::string episode_name(int index);

}  // namespace iaplan::runs
