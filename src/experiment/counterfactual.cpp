#include "iaplan/experiment/counterfactual.hpp"
#include "experiment/counterfactual_aggregate.hpp"
#include "experiment/counterfactual_report.hpp"

#include "iaplan/experiment/episode_runner.hpp"
#include "iaplan/runs/resume.hpp"

#include "iaplan/runs/worker_pool.hpp"
#include "iaplan/common/error.hpp"
#include "iaplan/common/files.hpp"
#include "iaplan/common/statistics.hpp"
#include "iaplan/data/record.hpp"
#include "iaplan/pipeline/counterfactual.hpp"
#include "iaplan/pipeline/predictors.hpp"
#include "iaplan/plan/constant_velocity_predictor.hpp"
#include "iaplan/predict/dataset.hpp"
#include "iaplan/sim/episode.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <set>

namespace iaplan::experiment {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr const char* kCv = "cv";

struct Model {
  std::string name;
  std::string file;      // empty: constant velocity
  std::string checksum;  // of the file, or "constant_velocity"
  std::shared_ptr<const HdvPredictor> predictor;
};

fs::path part_path(const fs::path& out, int scene) {
  return out / ".parts" / ("scene" + std::to_string(scene) + ".json");
}

// The scene's branches as predictor records (written before the part file; empty for a failed scene).
fs::path records_path(const fs::path& out, int scene) {
  return out / ".parts" / ("scene" + std::to_string(scene) + ".f32");
}

// One record per completed branch, the driven motion first (a scene whose driven replay failed gives none):
// the scene at the branch, the plan as the ego future, SUMO's target response as the target future.
std::string branch_records(const pipeline::CounterfactualScene& scene) {
  std::string bytes;
  if (!scene.ok || scene.branches.empty() || !scene.branches.front().ok) {
    return bytes;
  }
  std::vector<float> record(data::layout::kRecordFloats);
  for (std::size_t k = 0; k < scene.plans.size(); ++k) {
    const pipeline::BranchOutcome& b = scene.branches[k];
    if (!b.ok) {
      continue;
    }
    const PlanPath& plan = scene.plans[k].candidate ? scene.plans[k].candidate->path : scene.reference.av_future;
    data::write_record(
        scene.reference.scene, plan, b.target_future,
        {static_cast<float>(scene.index), static_cast<float>(scene.t_branch_s), static_cast<float>(k), -1.0f},
        record.data());
    bytes.append(reinterpret_cast<const char*>(record.data()), record.size() * sizeof(float));
  }
  return bytes;
}

const char* response_name(const sim::EpisodeSpec& spec) {
  using Kind = sim::EpisodeSpec::TargetResponse::Kind;
  switch (spec.target_response.kind) {
    case Kind::kYield:
      return "yield";
    case Kind::kContest:
      return "contest";
    case Kind::kNone:
      break;
  }
  return "none";
}

json true_response(const pipeline::BranchOutcome& b) {
  const RoadState& now = b.scene.hdv_history[kHistoryPoints - 1];
  return {{"ds_m", b.target_future.back().s_m - now.s_m}, {"dd_m", b.target_future.back().d_m - now.d_m},
          {"mean_speed_mps", b.target_mean_speed_mps},    {"min_speed_mps", b.target_min_speed_mps},
          {"max_decel_mps2", b.target_max_decel_mps2},    {"lane_change", b.target_changed_lane},
          {"min_distance_m", b.min_centre_distance_m},    {"collision", b.collision},
          {"av_tracking_rms_m", b.av_tracking_rms_m}};
}

// The kinds of a pair of plans, in name order: "lane_change+lane_keep", "braking+lane_change", ...
std::string pair_class(const std::string& a, const std::string& b) { return a < b ? a + "+" + b : b + "+" + a; }

// One scene in a worker: the branches (pipeline::run_scene), every model's what-if answer, the errors per
// branch and the (true, predicted) differences of every pair of candidate branches.
json score_scene(const pipeline::CounterfactualScene& scene, const std::vector<Model>& models, int index) {
  json j;
  j["scene"] = index;
  j["ok"] = scene.ok;
  j["reason"] = scene.reason;
  j["t_branch_s"] = scene.t_branch_s;
  j["kind"] = scene.reference.episode.spec.kind;
  j["target_response"] = response_name(scene.reference.episode.spec);
  j["branches"] = json::array();
  j["pairs"] = json::object();
  if (!scene.ok) {
    return j;
  }
  std::map<std::string, pipeline::ScenePrediction> predictions;
  for (const Model& m : models) {
    predictions[m.name] = pipeline::predict_scene(scene, *m.predictor);
    if (!predictions[m.name].ok) {
      j["model_errors"][m.name] = predictions[m.name].message;
    }
  }
  for (std::size_t k = 0; k < scene.plans.size(); ++k) {
    const pipeline::BranchOutcome& b = scene.branches[k];
    json row = {{"plan", k},
                {"kind", scene.plans[k].kind},
                {"description", scene.plans[k].description},
                {"ok", b.ok},
                {"reason", b.reason}};
    if (b.ok) {
      row["true"] = true_response(b);
      row["true"]["difference_to_driven_m"] =
          pipeline::path_distance(b.target_future, scene.branches.front().target_future).mean_m;
      for (const Model& m : models) {
        const pipeline::ScenePrediction& p = predictions[m.name];
        if (p.ok) {
          const pipeline::PathDistance e = pipeline::path_distance(p.paths[k], b.target_future);
          row["models"][m.name] = {{"ade_m", e.mean_m}, {"fde_m", e.final_m}};
        }
      }
    }
    j["branches"].push_back(row);
  }
  // Plan sensitivity over pairs of candidate branches (the driven motion, plan 0, is not a candidate).
  for (const Model& m : models) {
    const pipeline::ScenePrediction& p = predictions[m.name];
    if (!p.ok) {
      continue;
    }
    json pairs = json::array();
    for (std::size_t a = 1; a < scene.plans.size(); ++a) {
      for (std::size_t b = a + 1; b < scene.plans.size(); ++b) {
        if (!scene.branches[a].ok || !scene.branches[b].ok) {
          continue;
        }
        const double truth =
            pipeline::path_distance(scene.branches[a].target_future, scene.branches[b].target_future).mean_m;
        const double predicted = pipeline::path_distance(p.paths[a], p.paths[b]).mean_m;
        pairs.push_back({truth, predicted, pair_class(scene.plans[a].kind, scene.plans[b].kind)});
      }
    }
    j["pairs"][m.name] = pairs;
  }
  return j;
}

std::vector<Model> load_models(const std::vector<predict::ModelSpec>& specs) {
  std::vector<Model> models;
  std::set<std::string> names{kCv};
  for (const predict::ModelSpec& spec : specs) {
    if (spec.name == kCv) {
      throw InputError("--model '" + spec.name + "=" + spec.file.string() +
                       "': 'cv' is the constant-velocity baseline, which is always scored; choose another name");
    }
    if (!names.insert(spec.name).second) {
      throw InputError("--model: the name '" + spec.name + "' is given twice");
    }
    Model m;
    m.name = spec.name;
    m.file = spec.file.string();
    const pipeline::PredictorFiles files{m.file, ""};
    m.checksum = pipeline::predictor_identity(files);
    m.predictor = pipeline::load_predictor(m.name, files, 1);
    models.push_back(std::move(m));
  }
  Model cv;
  cv.name = kCv;
  cv.checksum = "constant_velocity";
  cv.predictor = std::make_shared<plan::ConstantVelocityPredictor>();
  models.push_back(std::move(cv));
  return models;
}

// Refuses a config or output directory the evaluation cannot use (InputError naming the key or the path).
void check_inputs(const AppConfig& config, const CounterfactualOptions& options) {
  if (config.sim.encounter.mode != "av_hdv") {
    throw InputError(config.source + ": encounter.mode '" + config.sim.encounter.mode +
                     "': the counterfactual evaluation needs av_hdv (an AV driven through the plant)");
  }
  if (config.policy == "sumo_driver") {
    throw InputError(config.source +
                     ": policy 'sumo_driver': the counterfactual evaluation replays the AV's plant commands; use "
                     "pipeline or scripted (--policy)");
  }
  if (fs::exists(options.out_dir) && !options.overwrite && !options.resume) {
    throw InputError("--out '" + options.out_dir +
                     "' already exists: pass --resume to continue it, --overwrite to replace its results, or "
                     "choose another --out");
  }
}

// The keys a resumed run must share with the run that wrote the directory.
json run_identity_json(const AppConfig& config, const CounterfactualOptions& options,
                       const std::vector<Model>& models) {
  json m = json::object();
  for (const Model& model : models) {
    m[model.name] = model.checksum;
  }
  return {{"command", "counterfactual"},
          {"config_hash", config.config_hash},
          {"seed", config.sim.seed},
          {"scenario", fs::path(config.sim.scenario.sumocfg).filename().string()},
          {"policy", config.policy},
          {"scenes", options.scenes},
          {"branch_delay_s", options.branch_delay_s},
          {"models", m},
          {"record_floats", data::layout::kRecordFloats},  // part files of another record layout are not resumed
          {"sumo_version", sim::sumo_version()}};
}

// Readies DIR: a fresh run starts without part files; a resumed one (after refusing another run) keeps the
// well-formed part files of its scenes and returns their indices.
std::set<int> prepare_dir(const fs::path& out, const json& identity, const CounterfactualOptions& options) {
  std::set<int> done;
  if (options.resume && runs::has_progress(out)) {
    runs::check_same_run(identity, runs::read_progress(out), out / "progress.json", "--resume");
    for (int k = 0; k < options.scenes; ++k) {
      const fs::path p = part_path(out, k);
      if (!fs::exists(p) || !fs::exists(records_path(out, k))) {
        continue;
      }
      const json j = json::parse(read_file(p), nullptr, false);
      if (j.is_object() && j.value("scene", -1) == k && j.contains("ok") && j.contains("branches")) {
        done.insert(k);
      } else {
        fs::remove(p);
      }
    }
  } else if (options.resume && fs::exists(out / "manifest.json")) {
    const json m = json::parse(read_file(out / "manifest.json"), nullptr, false);
    runs::check_same_run(identity, m.is_object() && m.contains("run") ? m["run"] : json::object(),
                         out / "manifest.json", "--resume");
    // A finished run: scored again from scratch (its part files are gone), same results.
  }
  if (done.empty()) {
    fs::remove_all(out / ".parts");
  }
  fs::create_directories(out / ".parts");
  runs::write_progress(out, identity);
  return done;
}

// The part file of every scene, in scene order; a scene without one is failed with the pool's reason.
std::vector<json> read_parts(const fs::path& out, int scenes, const std::map<int, std::string>& lost) {
  std::vector<json> parts;
  for (int k = 0; k < scenes; ++k) {
    const fs::path p = part_path(out, k);
    if (fs::exists(p)) {
      parts.push_back(json::parse(read_file(p)));
      continue;
    }
    const auto why = lost.find(k);
    parts.push_back({{"scene", k},
                     {"ok", false},
                     {"reason", why != lost.end() ? why->second : std::string("no result written")},
                     {"branches", json::array()},
                     {"pairs", json::object()}});
  }
  return parts;
}

// OUT/branches: every scene's branch records as a predictor data set (one episode per scene), which
// `iaplan compare-predictors --counterfactual` and `iaplan evaluate` read.
void write_branch_dataset(const fs::path& out, int scenes, const std::string& config_source) {
  predict::Dataset data;
  data.source = config_source;  // the scenes' config (the run folder's name would make two runs differ)
  for (int k = 0; k < scenes; ++k) {
    const fs::path p = records_path(out, k);
    if (!fs::exists(p)) {
      continue;
    }
    const std::string bytes = read_file(p);
    const auto n = static_cast<std::int64_t>(bytes.size() / (sizeof(float) * data::layout::kRecordFloats));
    if (n == 0) {
      continue;
    }
    char name[32];
    std::snprintf(name, sizeof name, "scene%06d", k);
    data.episodes.push_back({name, data.samples(), n, "av_hdv", {}});
    const std::size_t at = data.records.size();
    data.records.resize(at + static_cast<std::size_t>(n) * data::layout::kRecordFloats);
    std::memcpy(data.records.data() + at, bytes.data(),
                static_cast<std::size_t>(n) * data::layout::kRecordFloats * sizeof(float));
  }
  fs::create_directories(out / "branches");
  predict::write_dataset(out / "branches", data,
                         "iaplan counterfactual (per scene: the driven motion, then every completed candidate branch)");
}

json manifest_json(const AppConfig& config, const CounterfactualOptions& options,
                   const pipeline::CounterfactualOptions& scene_options, const std::vector<Model>& models,
                   const std::vector<json>& parts) {
  json manifest;
  manifest["format"] = "iaplan-counterfactual";
  manifest["version"] = 1;
  manifest["command"] = "counterfactual";
  manifest["config"] = config.source;
  manifest["config_hash"] = config.config_hash;
  manifest["seed"] = config.sim.seed;
  manifest["scenario"] = fs::path(config.sim.scenario.sumocfg).filename().string();
  manifest["sumo_version"] = sim::sumo_version();
  manifest["policy_before_branch"] = config.policy;
  if (config.policy == "pipeline") {
    manifest["pipeline_predictor"] = config.pipeline.predictor;
    manifest["mpc_solver"] = control::to_string(config.mpc.solver);
  }
  manifest["branch"] = {{"instant", "ego lane-change request + delay"}, {"delay_s", options.branch_delay_s}};
  manifest["tracker_gains"] = {{"position_1ps2", scene_options.tracker.position_1ps2},
                               {"speed_1ps", scene_options.tracker.speed_1ps},
                               {"lateral_1ps", scene_options.tracker.lateral_1ps},
                               {"heading_1ps", scene_options.tracker.heading_1ps}};
  manifest["scenes_requested"] = options.scenes;
  manifest["run"] = run_identity_json(config, options, models);
  for (const Model& m : models) {
    manifest["models"][m.name] = {{"file", m.file.empty() ? json("constant_velocity") : json(m.file)},
                                  {"checksum", m.checksum}};
  }
  manifest["scenes"] = json::array();
  for (const json& p : parts) {
    int ok = 0;
    int failed = 0;
    for (const json& b : p.at("branches")) {
      (b.at("ok").get<bool>() ? ok : failed)++;
    }
    manifest["scenes"].push_back({{"scene", p.at("scene")},
                                  {"status", p.at("ok").get<bool>() ? "ok" : "failed"},
                                  {"reason", p.at("reason")},
                                  {"branches_ok", ok},
                                  {"branches_failed", failed}});
  }
  return manifest;
}

}  // namespace

CounterfactualSummary run_counterfactual(const AppConfig& base, const CounterfactualOptions& options) {
  const fs::path out(options.out_dir);
  // 1. Inputs (config, models, scenario, policy), all checked before any scene runs.
  check_inputs(base, options);
  AppConfig config = base;
  // The branches replay the reference run up to the branching instant: no wall clock may decide anything.
  config.mpc.real_time = false;
  const std::vector<Model> models = load_models(options.models);
  sim::load_road(config.sim);  // validates the scenario (InputError naming it)
  const std::unique_ptr<sim::AvPolicy> policy = make_policy(config);
  const std::set<int> done = prepare_dir(out, run_identity_json(config, options, models), options);
  std::vector<int> todo;
  for (int k = 0; k < options.scenes; ++k) {
    if (done.count(k) == 0) {
      todo.push_back(k);
    }
  }
  if (!done.empty()) {
    std::fprintf(stderr, "[iaplan] resuming: %zu of %d scenes scored and kept, %zu to run\n", done.size(),
                 options.scenes, todo.size());
  }

  // 2. Scenes in worker processes, each writing its part file.
  pipeline::CounterfactualOptions scene_options;
  scene_options.branch_delay_s = options.branch_delay_s;
  runs::Progress progress(static_cast<int>(todo.size()), options.progress, "scenes");
  runs::PoolOptions pool;
  pool.jobs = options.jobs;
  pool.progress = &progress;
  pool.stop_on_signal = true;
  const auto run = [&](int t) {
    const int k = todo[static_cast<std::size_t>(t)];
    const pipeline::CounterfactualScene scene =
        pipeline::run_scene(config.sim, k, policy.get(), config.planner, scene_options);
    write_file_atomic(records_path(out, k), branch_records(scene));
    const json part = score_scene(scene, models, k);
    write_file_atomic(part_path(out, k), part.dump());
    return part.at("ok").get<bool>();
  };
  const runs::PoolResult result = runs::run_in_workers(static_cast<int>(todo.size()), run, pool);
  runs::throw_on_task_error(result.task_errors, options.out_dir);
  CounterfactualSummary s;
  if (result.stop_signal != 0 && (!result.not_started.empty() || !result.lost.empty())) {
    s.stop_signal = result.stop_signal;
    s.finished =
        static_cast<int>(done.size()) + progress.ok() + progress.failed() - static_cast<int>(result.lost.size());
    s.wall_s = progress.elapsed_s();
    return s;
  }
  std::map<int, std::string> lost;  // by scene
  for (const auto& [t, why] : result.lost) {
    lost[todo[static_cast<std::size_t>(t)]] = why;
  }

  // 3. Tables from the part files, in scene order.
  const std::vector<json> parts = read_parts(out, options.scenes, lost);
  std::vector<std::string> names;
  for (const Model& m : models) {
    names.push_back(m.name);
  }
  const CounterfactualTables tables = counterfactual_tables(parts, names, config, options.scenes);
  const json& summary = tables.summary;
  s.ok = tables.scenes_ok;
  s.failed = tables.scenes_failed;
  s.summary_markdown = counterfactual_markdown(summary, names, config, options, tables.failures);
  write_file_atomic(out / "branches.csv", tables.branches_csv);
  write_branch_dataset(out, options.scenes, config.source);
  write_file_atomic(out / "summary.json", summary.dump(1) + "\n");
  write_file_atomic(out / "summary.md", s.summary_markdown);
  write_file_atomic(out / "manifest.json", manifest_json(config, options, scene_options, models, parts).dump(1) + "\n");
  fs::remove_all(out / ".parts");
  fs::remove(out / "progress.json");
  s.wall_s = progress.elapsed_s();
  return s;
}

}  // namespace iaplan::experiment
