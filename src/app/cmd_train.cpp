// iaplan train: trains the interaction-aware predictor (teacher, hint, distill stages; DESIGN.md §6).
#include "app/app_config.hpp"
#include "app/cli_checks.hpp"
#include "app/command_registry.hpp"
#include "iaplan/predict/config.hpp"
#include "iaplan/predict/dataset.hpp"
#include "iaplan/predict/training.hpp"

#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

namespace iaplan::app {
namespace {

struct TrainArgs {
  std::string stage = "teacher";
  std::string data;
  std::string out;
  std::string config;
  std::string teacher;
  std::string init;
  unsigned long long seed = 1;
  int epochs = 0;
  int threads = 0;
  bool no_plan_input = false;
};

std::string format_duration(double s) {
  char buf[32];
  const long total = std::lround(s);
  std::snprintf(buf, sizeof(buf), "%ldm%02lds", total / 60, total % 60);
  return buf;
}

void run(const TrainArgs& args) {
  predict::TrainingRequest req;
  req.stage = predict::parse_training_stage(args.stage);
  const AppConfig config = load_app_config(args.config);
  req.model = config.predictor;
  req.training = config.training;
  if (args.epochs > 0) req.training.epochs = args.epochs;
  if (args.threads > 0) req.training.threads = args.threads;
  if (args.no_plan_input) req.model.plan_input = false;
  req.seed = args.seed;
  req.teacher_model = args.teacher;
  req.init_model = args.init;
  const predict::Dataset data = predict::read_dataset(args.data);
  std::cerr << "train: stage " << args.stage << ", " << data.samples() << " samples in " << data.episodes.size()
            << " episodes from " << args.data << ", seed " << args.seed << ", " << req.training.threads
            << " thread(s), plan input " << (req.model.plan_input ? "on" : "off (non-interactive ablation)") << "\n";
  req.on_epoch = [](const predict::EpochProgress& p) {
    char line[256];
    std::snprintf(line, sizeof(line),
                  "epoch %3d/%d  loss %.4f  val loss %.4f  val ADE %.3f m  FDE %.3f m  lr %.2e  %.0f samples/s  "
                  "ETA %s%s\n",
                  p.epoch, p.max_epochs, p.train_loss, p.validation_loss, p.validation_ade_m, p.validation_fde_m,
                  p.learning_rate, p.samples_per_s, format_duration(p.eta_s).c_str(), p.improved ? "  *" : "");
    std::cerr << line << std::flush;
  };
  const predict::TrainingReport r = predict::train_model(data, req, args.out);
  char line[320];
  std::snprintf(line, sizeof(line),
                "train: best epoch %d of %d: val ADE %.3f m, FDE %.3f m; %lld train / %lld validation samples; "
                "%.0f samples/s; wall %s; wrote %s\n",
                r.best_epoch, r.epochs_run, r.best_validation_ade_m, r.best_validation_fde_m,
                static_cast<long long>(r.train_samples), static_cast<long long>(r.validation_samples), r.samples_per_s,
                format_duration(r.wall_time_s).c_str(), args.out.c_str());
  std::cerr << line;
}

CommandRegistration reg{
    "train", [](CLI::App& app) {
      auto args = std::make_shared<TrainArgs>();
      auto* cmd = app.add_subcommand("train", "Train the interaction-aware HDV predictor");
      cmd->add_option("--stage", args->stage,
                      "teacher (SmoothL1; with --init: fine-tuning), hint (student encoder vs the teacher's h0), "
                      "distill (bounded distillation from the teacher)")
          ->check(checks::one_of({"teacher", "hint", "distill"}));
      cmd->add_option("--teacher", args->teacher, "Frozen teacher model (hint, distill)")
          ->check(checks::existing_file());
      cmd->add_option("--init", args->init,
                      "Start from this model's weights, architecture and normalisation (fine-tuning; distill "
                      "after hint)")
          ->check(checks::existing_file());
      cmd->add_option("--data", args->data, "Dataset directory (meta.json + samples.f32)")
          ->required()
          ->check(checks::existing_directory());
      cmd->add_option("--out", args->out, "Model file to write")->required()->check(checks::output_file());
      cmd->add_option("--config", args->config,
                      "YAML config (its predictor: and training: sections; e.g. configs/default.yaml)")
          ->check(checks::existing_file());
      cmd->add_option("--seed", args->seed, "Seed: split, initialisation, shuffling, dropout")
          ->check(checks::unsigned_integer());
      cmd->add_option("--epochs", args->epochs, "Override training.epochs")
          ->check(checks::integer_in(1, 100000, "an epoch count in [1, 100000]"));
      cmd->add_option("--threads", args->threads, "Override training.threads")
          ->check(checks::integer_in(1, 256, "a thread count in [1, 256]"));
      cmd->add_flag("--no-plan-input", args->no_plan_input,
                    "Non-interactive ablation: zero the AV plan input (stored in the model)");
      cmd->callback([args] { run(*args); });
    }};

}  // namespace
}  // namespace iaplan::app
