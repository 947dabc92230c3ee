// iaplan compare-predictors: the transfer-learning comparison of the paper's Figs. 9 and 11 over seeds and
// student-data sizes (docs/predictor.md, "Comparing predictors"). Every model is trained by an `iaplan train`
// worker process; the table scores them all on one test set.
#include "iaplan/experiment/app_config.hpp"
#include "app/cli_checks.hpp"
#include "app/command_registry.hpp"
#include "iaplan/runs/worker_pool.hpp"
#include "iaplan/common/error.hpp"
#include "iaplan/common/files.hpp"
#include "iaplan/predict/compare.hpp"
#include "iaplan/predict/dataset.hpp"
#include "iaplan/predict/training.hpp"
#include "iaplan/predict/transformer_predictor.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace iaplan::app {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr const char* kManifestFormat = "iaplan-compare-predictors";
const std::vector<std::string> kStudentNetworks = {"student", "hai", "ctf", "finetune"};

struct CompareArgs {
  std::string teacher_data;
  std::string student_data;
  std::string test;
  std::string out;
  std::string config;
  std::string teacher;
  std::string counterfactual;  // an `iaplan counterfactual` run (or its branches/ data set); empty: none
  int seeds = 3;
  std::string sizes = "0.01,0.05,0.2";
  std::string networks = "student,hai,ctf,finetune";
  std::vector<std::string> labels;
  int epochs = 0;
  int jobs = 1;
  unsigned long long subsample_seed = 1;
  bool resume = false;
};

/// A dataset directory with its checksum (the identity a resumed run is checked against).
struct Source {
  fs::path path;
  predict::Dataset data;
  std::string checksum;
};

Source read_source(const std::string& path) {
  Source s{path, predict::read_dataset(path), {}};
  s.checksum = predict::dataset_checksum(s.data);
  return s;
}

/// One model to train: an `iaplan train` command.
struct ModelJob {
  predict::ComparedModel model;
  fs::path data;
  const predict::Dataset* dataset = nullptr;
  runs::WorkerJob worker;
};

std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

std::string command_line(const CompareArgs& a) {
  std::string cmd = "iaplan compare-predictors";
  if (!a.teacher_data.empty()) cmd += " --teacher-data " + a.teacher_data;
  if (!a.teacher.empty()) cmd += " --teacher " + a.teacher;
  cmd += " --student-data " + a.student_data + " --test " + a.test + " --seeds " + std::to_string(a.seeds) +
         " --student-sizes " + a.sizes + " --networks " + a.networks + " --out " + a.out;
  if (!a.config.empty()) cmd += " --config " + a.config;
  if (a.epochs > 0) cmd += " --epochs " + std::to_string(a.epochs);
  for (const auto& l : a.labels) cmd += " --label " + l;
  cmd += " --jobs " + std::to_string(a.jobs);
  if (a.subsample_seed != 1) cmd += " --subsample-seed " + std::to_string(a.subsample_seed);
  return cmd;
}

/// `git rev-parse HEAD` of the source tree this binary was built from, if it is still there.
json git_revision() {
  const fs::path dir = fs::path(__FILE__).parent_path();
  const auto run = [&](const std::string& args) {
    std::string out;
    const std::string cmd = "git -C '" + dir.string() + "' " + args + " 2>/dev/null";
    if (FILE* pipe = ::popen(cmd.c_str(), "r")) {
      char buf[256];
      while (std::fgets(buf, sizeof buf, pipe) != nullptr) out += buf;
      ::pclose(pipe);
    }
    return out;
  };
  std::string revision = run("rev-parse HEAD");
  while (!revision.empty() && (revision.back() == '\n' || revision.back() == '\r')) revision.pop_back();
  if (revision.empty()) return json();
  return json{{"revision", revision}, {"dirty", !run("status --porcelain --untracked-files=no").empty()}};
}

/// What a resumed run must share with the run that wrote OUT (compared key by key).
json run_settings(const CompareArgs& a, const experiment::AppConfig& config, const Source* teacher_data,
                  const Source& student, const Source& test, const std::string& teacher_checksum) {
  json s{{"student_data", {{"checksum", student.checksum}, {"samples", student.data.samples()}}},
         {"test", {{"checksum", test.checksum}, {"samples", test.data.samples()}}},
         {"seeds", a.seeds},
         {"student_sizes", predict::parse_student_sizes(a.sizes, "--student-sizes")},
         {"networks", split_list(a.networks)},
         {"epochs", a.epochs},
         {"subsample_seed", a.subsample_seed},
         {"config_hash", config.config_hash}};
  s["teacher_data"] =
      teacher_data ? json{{"checksum", teacher_data->checksum}, {"samples", teacher_data->data.samples()}} : json();
  s["teacher_model"] = a.teacher.empty() ? json() : json{{"checksum", teacher_checksum}};
  return s;
}

std::vector<std::string> settings_differences(const json& stored, const json& current) {
  std::vector<std::string> out;
  for (auto it = current.begin(); it != current.end(); ++it) {
    const json& before = stored.contains(it.key()) ? stored.at(it.key()) : json();
    if (before != it.value()) out.push_back(it.key() + ": " + before.dump() + " vs " + it.value().dump());
  }
  return out;
}

/// Refuses an OUT that holds something else, or (with --resume) a different run.
void check_output_directory(const CompareArgs& a, const json& settings) {
  const fs::path manifest = fs::path(a.out) / "manifest.json";
  if (fs::exists(manifest)) {
    json stored;
    try {
      stored = json::parse(read_file(manifest));
    } catch (const json::exception& e) {
      throw InputError(manifest.string() + ": not valid JSON: " + e.what());
    }
    if (stored.value("format", "") != kManifestFormat) {
      throw InputError(manifest.string() + " is not a compare-predictors manifest; choose another --out");
    }
    if (!a.resume) {
      throw InputError("--out " + a.out +
                       " already holds a compare-predictors run: add --resume to continue it, or choose another --out");
    }
    const auto diff = settings_differences(stored.value("settings", json::object()), settings);
    if (!diff.empty()) {
      std::string msg = "--out " + a.out + " holds a different compare-predictors run (stored vs now):";
      for (const auto& d : diff) msg += " " + d + ";";
      throw InputError(msg + " choose another --out");
    }
  } else if (fs::exists(a.out) && !fs::is_empty(a.out)) {
    throw InputError("--out " + a.out + " exists and is not a compare-predictors run; choose another --out");
  }
}

/// The request `iaplan train` builds for a job (to compute the run key a finished model must carry).
predict::TrainingRequest training_request(const experiment::AppConfig& config, const CompareArgs& a,
                                          const std::string& recipe, int seed, const fs::path& teacher) {
  predict::TrainingRequest req;
  req.recipe = predict::parse_training_recipe(recipe);
  req.model = config.predictor;
  req.training = config.training;
  if (a.epochs > 0) req.training.epochs = a.epochs;
  req.training.threads = 1;
  req.seed = static_cast<std::uint64_t>(seed);
  if (recipe != "teacher" && recipe != "hai") req.teacher_model = teacher;
  return req;
}

ModelJob make_job(const CompareArgs& a, const predict::ComparedModel& m, const fs::path& data,
                  const predict::Dataset& dataset, const fs::path& teacher) {
  ModelJob job{m, data, &dataset, {}};
  job.worker.id = m.network + (m.size.empty() ? "" : "_size" + m.size) + "_seed" + std::to_string(m.seed);
  job.worker.log = fs::path(a.out) / "logs" / (job.worker.id + ".log");
  auto& w = job.worker.args;
  w = {"train",         "--stage",     m.network,
       "--data",        data.string(), "--out",
       m.file.string(), "--seed",      std::to_string(m.seed),
       "--threads",     "1",           "--resume"};
  if (m.network != "teacher" && m.network != "hai") w.insert(w.end(), {"--teacher", teacher.string()});
  if (!a.config.empty()) w.insert(w.end(), {"--config", a.config});
  if (a.epochs > 0) w.insert(w.end(), {"--epochs", std::to_string(a.epochs)});
  return job;
}

/// True if the job's model exists and was trained by exactly this job; InputError if it was trained by
/// another run.
bool finished(const ModelJob& job, const experiment::AppConfig& config, const CompareArgs& a, const fs::path& teacher) {
  if (!fs::exists(job.model.file)) return false;
  const auto predictor = predict::TransformerPredictor::load(job.model.file);
  const json provenance = json::parse(predictor->training_json());
  const std::string stored = provenance.contains("run_key") ? provenance["run_key"].dump() : "{}";
  const std::string expected =
      predict::training_run_key(*job.dataset, training_request(config, a, job.model.network, job.model.seed, teacher));
  const auto diff = predict::run_key_differences(stored, expected, false);
  if (!diff.empty()) {
    std::string msg = job.model.file.string() + " was trained by a different run (file vs now):";
    for (const auto& d : diff) msg += " " + d + ";";
    throw InputError(msg + " remove it or choose another --out");
  }
  return true;
}

/// The scores of every compared model: the test-set metrics, and the what-if scores on the branches of an
/// `iaplan counterfactual` run when one is given (DESIGN.md §12). Their columns appear in table.md and
/// table.json.
std::vector<std::unique_ptr<predict::ModelScorer>> make_scorers(const predict::Dataset& test,
                                                                const predict::Dataset* branches) {
  std::vector<std::unique_ptr<predict::ModelScorer>> scorers;
  scorers.push_back(std::make_unique<predict::TestSetScorer>(test));
  if (branches != nullptr) scorers.push_back(std::make_unique<predict::CounterfactualScorer>(*branches));
  return scorers;
}

/// The branches data set of --counterfactual: DIR/branches of a counterfactual run, or DIR itself.
fs::path branches_dir(const std::string& option) {
  fs::path run = fs::path(option) / "branches";
  if (fs::exists(run / "meta.json")) return run;
  if (fs::exists(fs::path(option) / "meta.json")) return option;
  throw InputError("--counterfactual " + option +
                   ": neither a finished `iaplan counterfactual` run (no branches/meta.json) nor its branches data "
                   "set (no meta.json)");
}

json manifest_json(const CompareArgs& a, const json& settings, const std::vector<predict::StudentSize>& sizes,
                   const std::vector<ModelJob>& jobs, const std::string& state) {
  json size_list = json::array();
  for (const auto& z : sizes) {
    size_list.push_back({{"label", z.label},
                         {"requested_samples", z.requested_samples},
                         {"samples", z.samples},
                         {"episodes", z.episodes},
                         {"capped", z.capped},
                         {"data", (fs::path(a.out) / "data" / ("size_" + z.label)).string()}});
  }
  json job_list = json::array();
  for (const auto& j : jobs) {
    job_list.push_back({{"id", j.worker.id},
                        {"network", j.model.network},
                        {"size", j.model.size},
                        {"seed", j.model.seed},
                        {"data", j.data.string()},
                        {"model", j.model.file.string()},
                        {"log", j.worker.log.string()},
                        {"command", runs::job_command_line(j.worker)}});
  }
  return json{{"format", kManifestFormat},
              {"version", 1},
              {"state", state},
              {"command", command_line(a)},
              {"git", git_revision()},
              {"sources",
               {{"teacher_data", a.teacher_data},
                {"student_data", a.student_data},
                {"test", a.test},
                {"teacher_model", a.teacher},
                {"counterfactual", a.counterfactual},
                {"config", a.config}}},
              {"settings", settings},
              {"sizes", size_list},
              {"jobs", job_list}};
}

/// Runs `jobs` with `parallel` workers; exits 130/143 after SIGINT/SIGTERM, throws if a job failed.
void run_jobs(const CompareArgs& a, const std::vector<const ModelJob*>& todo, int parallel) {
  std::vector<runs::WorkerJob> workers;
  for (const ModelJob* j : todo) workers.push_back(j->worker);
  int done = 0;
  std::vector<std::string> failed;
  runs::PoolOptions pool;
  pool.jobs = parallel;
  pool.stop_on_signal = true;  // the running trainings checkpoint and exit
  pool.on_done = [&](int k, const runs::WorkerOutcome& o) {
    const runs::WorkerJob& w = workers[static_cast<std::size_t>(k)];
    ++done;
    if (o.ok()) {
      std::fprintf(stderr, "compare-predictors: [%d/%zu] %s done\n", done, workers.size(), w.id.c_str());
    } else if (o.exit_code != 130 && o.exit_code != 143) {
      failed.push_back(w.id + " (" + o.describe() + "; log " + w.log.string() + ")");
    }
  };
  const runs::PoolResult r = runs::run_in_workers(workers, pool);
  if (r.stop_signal != 0) {
    std::cerr << "compare-predictors: interrupted by " << (r.stop_signal == SIGINT ? "SIGINT" : "SIGTERM")
              << "; finished models and the running jobs' checkpoints are kept. Resume with:\n  " << command_line(a)
              << " --resume\n"
              << std::flush;
    std::exit(128 + r.stop_signal);
  }
  if (!failed.empty()) {
    std::string msg = "compare-predictors: training failed for:";
    for (const auto& f : failed) msg += "\n  " + f;
    throw std::runtime_error(msg);
  }
}

/// Display names of --label NETWORK=NAME.
std::map<std::string, std::string> parse_labels(const std::vector<std::string>& specs) {
  const std::set<std::string> known{"teacher", "student", "hai", "ctf", "finetune", "cv", "ca"};
  std::map<std::string, std::string> labels;
  for (const auto& l : specs) {
    const auto eq = l.find('=');
    const std::string network = l.substr(0, eq);
    if (eq == std::string::npos || eq + 1 == l.size() || !known.count(network)) {
      throw InputError("--label '" + l +
                       "': expected NETWORK=NAME with NETWORK one of teacher, student, hai, ctf, "
                       "finetune, cv, ca");
    }
    labels[network] = l.substr(eq + 1);
  }
  return labels;
}

/// The student-data subsamples (nested, by episode, fixed seed), written to OUT/data/size_<label> for the
/// workers; each Dataset's source is its directory.
std::vector<predict::StudentSize> make_subsets(const CompareArgs& a, const Source& student, const Source* teacher_data,
                                               std::vector<predict::Dataset>& subsets) {
  std::vector<predict::StudentSize> sizes;
  for (const auto& label : predict::parse_student_sizes(a.sizes, "--student-sizes")) {
    predict::StudentSize z;
    z.label = label;
    if (label == "all") {
      z.requested_samples = student.data.samples();
    } else {
      if (teacher_data == nullptr) {
        throw InputError("--student-sizes " + label + " is a fraction of the teacher set: it needs --teacher-data");
      }
      z.fraction = std::stod(label);
      z.requested_samples = std::llround(z.fraction * static_cast<double>(teacher_data->data.samples()));
    }
    predict::Dataset subset = predict::subsample_episodes(student.data, a.subsample_seed, z);
    const fs::path dir = fs::path(a.out) / "data" / ("size_" + label);
    predict::write_dataset(dir, subset, "iaplan compare-predictors (subsample of " + a.student_data + ")");
    subset.source = dir.string();
    sizes.push_back(z);
    subsets.push_back(std::move(subset));
    if (z.capped) {
      std::fprintf(stderr, "compare-predictors: size %s asks for %lld samples; the student set has %lld: capped\n",
                   label.c_str(), static_cast<long long>(z.requested_samples),
                   static_cast<long long>(student.data.samples()));
    }
  }
  return sizes;
}

/// Scores the teacher, every trained model and the baselines on the test set and writes table.md/json.
void write_tables(const CompareArgs& a, const std::vector<ModelJob>& jobs, std::size_t first_student,
                  const fs::path& teacher, const std::vector<predict::StudentSize>& sizes,
                  const std::vector<std::string>& networks, const Source& test, const predict::Dataset* branches) {
  std::vector<predict::ComparedModel> models;
  models.push_back({"teacher", "", a.teacher.empty() ? 1 : 0, teacher});
  for (std::size_t i = first_student; i < jobs.size(); ++i) models.push_back(jobs[i].model);
  models.push_back({"cv", "", 0, {}});
  models.push_back({"ca", "", 0, {}});
  const auto scorers = make_scorers(test.data, branches);
  std::vector<const predict::ModelScorer*> scorer_list;
  predict::CompareTable table;
  for (const auto& s : scorers) {
    scorer_list.push_back(s.get());
    for (const auto& c : s->columns()) table.columns.push_back(c);
  }
  table.sizes = sizes;
  table.networks = {"teacher"};
  for (const auto& n : kStudentNetworks) {
    if (std::find(networks.begin(), networks.end(), n) != networks.end()) table.networks.push_back(n);
  }
  table.networks.insert(table.networks.end(), {"cv", "ca"});
  table.labels = parse_labels(a.labels);
  table.test_source = a.test;
  table.test_samples = test.data.samples();
  table.models = predict::score_models(models, scorer_list);
  const std::string markdown = predict::compare_table_markdown(table);
  write_file_atomic(fs::path(a.out) / "table.md", markdown);
  write_file_atomic(fs::path(a.out) / "table.json", predict::compare_table_json(table));
  std::cout << markdown;
}

void run(const CompareArgs& a) {
  // 1. Options, config and data; refuse an OUT that holds something else.
  const auto networks = split_list(a.networks);
  for (const auto& n : networks) {
    if (std::find(kStudentNetworks.begin(), kStudentNetworks.end(), n) == kStudentNetworks.end()) {
      throw InputError("--networks: unknown network '" + n + "' (student, hai, ctf, finetune)");
    }
  }
  parse_labels(a.labels);
  if (a.teacher.empty() && a.teacher_data.empty()) {
    throw InputError("compare-predictors needs --teacher-data (to train the teacher) or --teacher (a trained one)");
  }
  const experiment::AppConfig config = experiment::load_app_config(a.config);
  std::unique_ptr<Source> teacher_data;
  if (!a.teacher_data.empty()) teacher_data = std::make_unique<Source>(read_source(a.teacher_data));
  const Source student = read_source(a.student_data);
  const Source test = read_source(a.test);
  std::unique_ptr<predict::Dataset> branches;  // scoring only: not part of the run's identity
  if (!a.counterfactual.empty()) {
    branches = std::make_unique<predict::Dataset>(predict::read_dataset(branches_dir(a.counterfactual)));
    predict::CounterfactualScorer check(*branches);  // refuses a data set without candidate branches now
  }
  const std::string teacher_checksum = a.teacher.empty() ? std::string() : fnv1a_hex(read_file(a.teacher));
  const json settings = run_settings(a, config, teacher_data.get(), student, test, teacher_checksum);
  check_output_directory(a, settings);

  // 2. Student-data subsamples; 3. the models: the teacher (unless given), then per size, seed and network.
  std::vector<predict::Dataset> subsets;
  const std::vector<predict::StudentSize> sizes = make_subsets(a, student, teacher_data.get(), subsets);
  const fs::path models_dir = fs::path(a.out) / "models";
  const fs::path teacher = a.teacher.empty() ? models_dir / "teacher.pt" : fs::path(a.teacher);
  std::vector<ModelJob> jobs;
  if (a.teacher.empty()) {
    jobs.push_back(make_job(a, {"teacher", "", 1, teacher}, a.teacher_data, teacher_data->data, teacher));
  }
  for (std::size_t z = 0; z < sizes.size(); ++z) {
    for (int seed = 1; seed <= a.seeds; ++seed) {
      for (const auto& n : networks) {
        const fs::path file = models_dir / (n + "_size" + sizes[z].label + "_seed" + std::to_string(seed) + ".pt");
        jobs.push_back(make_job(a, {n, sizes[z].label, seed, file}, subsets[z].source, subsets[z], teacher));
      }
    }
  }
  write_file_atomic(fs::path(a.out) / "manifest.json", manifest_json(a, settings, sizes, jobs, "training").dump(1));

  // 4. Train what is not finished yet: the teacher first (the students need it), then the rest.
  const auto train_missing = [&](std::size_t first, std::size_t last, int parallel) {
    std::vector<const ModelJob*> todo;
    for (std::size_t i = first; i < last; ++i) {
      if (!finished(jobs[i], config, a, teacher)) todo.push_back(&jobs[i]);
    }
    std::fprintf(stderr, "compare-predictors: %zu of %zu models finished, training %zu with %d worker(s)\n",
                 (last - first) - todo.size(), last - first, todo.size(), parallel);
    run_jobs(a, todo, parallel);
  };
  const std::size_t first_student = a.teacher.empty() ? 1 : 0;
  if (first_student == 1) train_missing(0, 1, 1);
  train_missing(first_student, jobs.size(), a.jobs);

  // 5. Scores on the one test set, the tables, the final manifest.
  write_tables(a, jobs, first_student, teacher, sizes, networks, test, branches.get());
  write_file_atomic(fs::path(a.out) / "manifest.json", manifest_json(a, settings, sizes, jobs, "complete").dump(1));
  std::fprintf(stderr,
               "compare-predictors: wrote %s/table.md and table.json; figures: /usr/bin/python3 "
               "scripts/plot_compare_predictors.py %s\n",
               a.out.c_str(), a.out.c_str());
}

CommandRegistration reg{
    "compare-predictors", [](CLI::App& app) {
      auto args = std::make_shared<CompareArgs>();
      auto* cmd = app.add_subcommand(
          "compare-predictors",
          "Train the teacher and, per seed and student-data size, student, hai, ctf and finetune; score them and "
          "the cv/ca baselines on one test set (table.md, table.json)");
      cmd->add_option("--teacher-data", args->teacher_data, "Dataset the teacher is trained on (HDV-HDV)")
          ->check(checks::existing_directory());
      cmd->add_option("--teacher", args->teacher,
                      "Use this trained teacher instead of training one (--teacher-data then only sets the sizes)")
          ->check(checks::existing_file());
      cmd->add_option("--student-data", args->student_data, "Dataset the students are trained on (AV-HDV)")
          ->required()
          ->check(checks::existing_directory());
      cmd->add_option("--test", args->test, "Dataset every model is scored on")
          ->required()
          ->check(checks::existing_directory());
      cmd->add_option("--counterfactual", args->counterfactual,
                      "An `iaplan counterfactual` run: also score every model on its branches (what-if ADE/FDE "
                      "over the candidate plans, plan sensitivity r and slope)")
          ->check(checks::existing_directory());
      cmd->add_option("--seeds", args->seeds, "Seeds 1..N per network and size")
          ->check(checks::integer_in(1, 1000, "a seed count in [1, 1000]"));
      cmd->add_option("--student-sizes", args->sizes,
                      "Comma-separated fractions of the teacher set's sample count (subsampled from the student "
                      "set by episode; larger than the student set: capped), or 'all'");
      cmd->add_option("--networks", args->networks, "Which of student,hai,ctf,finetune to train");
      cmd->add_option("--label", args->labels, "NETWORK=NAME: display name in the tables and figures (repeatable)");
      cmd->add_option("--out", args->out, "Output directory")->required()->check(checks::output_directory());
      cmd->add_option("--config", args->config, "YAML config passed to every training (predictor:, training:)")
          ->check(checks::existing_file());
      cmd->add_option("--epochs", args->epochs, "Override training.epochs")
          ->check(checks::integer_in(1, 100000, "an epoch count in [1, 100000]"));
      cmd->add_option("--jobs", args->jobs, "Worker processes (one torch thread each); results do not depend on it")
          ->check(checks::integer_in(1, 256, "a number of worker processes in [1, 256]"));
      cmd->add_option("--subsample-seed", args->subsample_seed, "Seed of the student-data subsamples")
          ->check(checks::unsigned_integer());
      cmd->add_flag("--resume", args->resume,
                    "Continue the run in --out: keep finished models (checked), continue interrupted ones from "
                    "their checkpoints, train the rest");
      cmd->callback([args] { run(*args); });
    }};

}  // namespace
}  // namespace iaplan::app
