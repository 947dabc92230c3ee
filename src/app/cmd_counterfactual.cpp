// iaplan counterfactual: what-if evaluation of predictors against SUMO re-simulation
// (iaplan/experiment/counterfactual.hpp).
#include "app/cli_checks.hpp"
#include "app/command_registry.hpp"
#include "iaplan/experiment/counterfactual.hpp"
#include "iaplan/runs/batch.hpp"
#include "iaplan/runs/resume.hpp"
#include "iaplan/common/error.hpp"

#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

namespace iaplan::app {
namespace {

struct CounterfactualArgs {
  std::string config;
  std::vector<std::string> models;
  int scenes = 0;
  std::string out;
  std::string policy;
  int jobs = 1;
  unsigned long long seed = 0;
  bool seed_given = false;
  double branch_delay_s = 0.0;
  bool overwrite = false;
  bool resume = false;
  bool quiet = false;
};

const CommandRegistration counterfactual_command{
    "counterfactual", [](CLI::App& app) {
      auto args = std::make_shared<CounterfactualArgs>();
      auto* cmd = app.add_subcommand(
          "counterfactual",
          "What-if evaluation: branch each scene at the AV's lane-change request, drive every planner candidate "
          "in SUMO, and score the models' predicted target responses (ADE/FDE per plan, plan sensitivity); "
          "writes branches.csv, summary.md, summary.json, manifest.json");
      cmd->add_option("--config", args->config, "YAML config (configs/default.yaml)")
          ->required()
          ->check(checks::existing_file());
      cmd->add_option("--model", args->models,
                      "NAME=FILE, repeatable (the constant-velocity baseline `cv` is always scored)")
          ->check(checks::model_spec());
      cmd->add_option("--scenes", args->scenes, "number of scenes (episode indices 0 … N−1 of the config)")
          ->required()
          ->check(checks::integer_in(1, 1000000, "a number of scenes in [1, 1000000]"));
      cmd->add_option("--out", args->out, "output directory (must not exist unless --overwrite)")
          ->required()
          ->check(checks::output_directory());
      cmd->add_option("--jobs", args->jobs, "worker processes")
          ->check(checks::integer_in(1, 256, "a number of worker processes in [1, 256]"));
      cmd->add_option_function<unsigned long long>(
             "--seed",
             [args](const unsigned long long& s) {
               args->seed = s;
               args->seed_given = true;
             },
             "run seed (overrides the config's seed)")
          ->check(checks::unsigned_integer());
      cmd->add_option("--policy", args->policy,
                      "who drives the AV before the branching instant: pipeline or scripted (default: the "
                      "config's policy)")
          ->check(checks::one_of({"pipeline", "scripted"}));
      cmd->add_option("--branch-delay", args->branch_delay_s,
                      "branching instant after the AV's lane-change request [s] (default 0)")
          ->check(checks::number_in(0.0, 10.0, "a delay in [0, 10] s"));
      cmd->add_flag("--overwrite", args->overwrite, "replace the results in an existing --out");
      cmd->add_flag("--resume", args->resume,
                    "continue the run in --out (interrupted): keep the scenes already scored; refuses another run")
          ->excludes("--overwrite");
      cmd->add_flag("--quiet", args->quiet, "no progress output");
      cmd->callback([args] {
        experiment::CounterfactualOptions options;
        options.scenes = args->scenes;
        experiment::AppConfig config = experiment::load_app_config(args->config);
        if (args->seed_given) {
          config.sim.seed = args->seed;
        }
        if (!args->policy.empty()) {
          experiment::set_policy(config, args->policy, "--policy");
        }
        for (const auto& m : args->models) {
          options.models.push_back(predict::parse_model_spec(m));
        }
        options.out_dir = args->out;
        options.jobs = args->jobs;
        options.overwrite = args->overwrite;
        options.resume = args->resume;
        options.progress = !args->quiet;
        options.branch_delay_s = args->branch_delay_s;
        const experiment::CounterfactualSummary s = experiment::run_counterfactual(config, options);
        if (s.stop_signal != 0) {
          throw ExitWith(128 + s.stop_signal, "interrupted by " + runs::signal_name(s.stop_signal) + ": " +
                                                  std::to_string(s.finished) + " of " + std::to_string(args->scenes) +
                                                  " scenes are scored and recorded in " + args->out +
                                                  "/.parts (no tables yet). " + runs::resume_hint());
        }
        std::cout << s.summary_markdown;
        std::fprintf(stderr, "[iaplan] counterfactual: %d scenes scored, %d failed in %.1f s -> %s/summary.md\n", s.ok,
                     s.failed, s.wall_s, args->out.c_str());
        if (s.ok == 0) {
          throw std::runtime_error("every scene failed; see " + args->out + "/manifest.json for the reasons");
        }
      });
    }};

}  // namespace
}  // namespace iaplan::app
