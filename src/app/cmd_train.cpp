// iaplan train: trains the interaction-aware predictor (the transfer-learning stages and recipes of
// DESIGN.md §6), with a checkpoint after every epoch, --resume, and a clean stop on SIGINT/SIGTERM.
#include "iaplan/experiment/app_config.hpp"
#include "app/cli_checks.hpp"
#include "app/command_registry.hpp"
#include "iaplan/predict/config.hpp"
#include "iaplan/predict/dataset.hpp"
#include "iaplan/predict/training.hpp"

#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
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
  bool resume = false;
};

constexpr const char* kStageHelp =
    "What to train (paper Section III-B, Algorithm 1):\n"
    "  teacher   SmoothL1 on the data, 80/20 split (the teacher on HDV-HDV data; with --init: fine-tuning)\n"
    "  hint      student encoder only, L_gui = 1/2 |h0_T - h0_S|^2 against --teacher (Fig. 5b), 90/10\n"
    "  distill   whole student, SmoothL1 + 0.4 L_T bounded by --teacher (Fig. 5c), 90/10; --init: start weights\n"
    "  student   hint, then distill from the hint stage's weights (= hint + distill --init); writes OUT.hint.pt\n"
    "            too; starts as training.student_init says (teacher_decoder in the shipped configs, random in\n"
    "            Algorithm 1); needs --teacher\n"
    "  hai       HAI baseline: the teacher loss from scratch on this (AV-HDV) data only, 90/10\n"
    "  ctf       CTF baseline: distill without the hint stage, random initialisation; needs --teacher\n"
    "  finetune  the --teacher's weights trained further on this data with the teacher loss, 90/10";

volatile std::sig_atomic_t g_signal = 0;

extern "C" void on_stop_signal(int signo) { g_signal = signo; }

std::string format_duration(double s) {
  char buf[32];
  const long total = std::lround(s);
  std::snprintf(buf, sizeof(buf), "%ldm%02lds", total / 60, total % 60);
  return buf;
}

/// The command line that continues this run.
std::string resume_command(const TrainArgs& a) {
  std::string cmd = "iaplan train --stage " + a.stage + " --data " + a.data + " --out " + a.out;
  if (!a.config.empty()) cmd += " --config " + a.config;
  if (!a.teacher.empty()) cmd += " --teacher " + a.teacher;
  if (!a.init.empty()) cmd += " --init " + a.init;
  cmd += " --seed " + std::to_string(a.seed);
  if (a.epochs > 0) cmd += " --epochs " + std::to_string(a.epochs);
  if (a.threads > 0) cmd += " --threads " + std::to_string(a.threads);
  if (a.no_plan_input) cmd += " --no-plan-input";
  return cmd + " --resume";
}

void run(const TrainArgs& args) {
  predict::TrainingRequest req;
  req.recipe = predict::parse_training_recipe(args.stage);
  const experiment::AppConfig config = experiment::load_app_config(args.config);
  req.model = config.predictor;
  req.training = config.training;
  if (args.epochs > 0) req.training.epochs = args.epochs;
  if (args.threads > 0) req.training.threads = args.threads;
  if (args.no_plan_input) req.model.plan_input = false;
  req.seed = args.seed;
  req.teacher_model = args.teacher;
  req.init_model = args.init;
  req.resume = args.resume;
  const predict::Dataset data = predict::read_dataset(args.data);
  std::cerr << "train: stage " << args.stage << ", " << data.samples() << " samples in " << data.episodes.size()
            << " episodes from " << args.data << ", seed " << args.seed << ", " << req.training.threads
            << " thread(s), plan input " << (req.model.plan_input ? "on" : "off (non-interactive ablation)") << "\n";
  req.on_phase_start = [](const predict::PhaseStart& p) {
    std::cerr << "train: phase " << p.phase_index << " (" << p.phase << ")"
              << (p.init_model.empty() ? ", fresh initialisation" : ", from " + p.init_model.string())
              << (p.resumed_after_epoch > 0
                      ? ", resumed from its checkpoint after epoch " + std::to_string(p.resumed_after_epoch)
                      : "")
              << "\n";
  };
  req.on_epoch = [](const predict::EpochProgress& p) {
    char line[300];
    std::snprintf(line, sizeof(line),
                  "%s%3d/%d  loss %.4f  val loss %.4f  val ADE %.3f m  FDE %.3f m  lr %.2e  %.0f samples/s  "
                  "ETA %s%s\n",
                  p.phase_count > 1 ? (p.phase + " epoch ").c_str() : "epoch ", p.epoch, p.max_epochs, p.train_loss,
                  p.validation_loss, p.validation_ade_m, p.validation_fde_m, p.learning_rate, p.samples_per_s,
                  format_duration(p.eta_s).c_str(), p.improved ? "  *" : "");
    std::cerr << line << std::flush;
  };
  req.stop_requested = [] { return g_signal != 0; };
  struct sigaction action {};
  action.sa_handler = on_stop_signal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);

  const predict::TrainingReport r = predict::train_model(data, req, args.out);
  if (r.interrupted) {
    const int signo = static_cast<int>(g_signal);
    std::cerr << "train: interrupted by " << (signo == SIGINT ? "SIGINT" : "SIGTERM") << "; the current epoch was "
              << "abandoned; "
              << (r.epochs_run > 0
                      ? "checkpoint " + r.checkpoint.string() + " holds epoch " + std::to_string(r.epochs_run)
                      : std::string("no epoch of this phase was completed"))
              << ". Resume with:\n  " << resume_command(args) << "\n"
              << std::flush;
    std::exit(128 + signo);
  }
  char line[400];
  std::snprintf(line, sizeof(line),
                "train: best epoch %d of %d: val ADE %.3f m, FDE %.3f m; %lld train / %lld validation samples; "
                "%.0f samples/s; wall %s; wrote %s (checkpoint %s)\n",
                r.best_epoch, r.epochs_run, r.best_validation_ade_m, r.best_validation_fde_m,
                static_cast<long long>(r.train_samples), static_cast<long long>(r.validation_samples), r.samples_per_s,
                format_duration(r.wall_time_s).c_str(), args.out.c_str(), r.checkpoint.c_str());
  std::cerr << line;
}

CommandRegistration reg{
    "train", [](CLI::App& app) {
      auto args = std::make_shared<TrainArgs>();
      auto* cmd = app.add_subcommand("train", "Train the interaction-aware HDV predictor");
      cmd->add_option("--stage", args->stage, kStageHelp)->check(checks::one_of(predict::training_recipe_names()));
      cmd->add_option("--teacher", args->teacher, "Frozen teacher model (hint, distill, student, ctf, finetune)")
          ->check(checks::existing_file());
      cmd->add_option("--init", args->init,
                      "Start from this model's weights, architecture and normalisation (teacher: fine-tuning; "
                      "distill: the hint-stage student)")
          ->check(checks::existing_file());
      cmd->add_option("--data", args->data, "Dataset directory (meta.json + samples.f32)")
          ->required()
          ->check(checks::existing_directory());
      cmd->add_option("--out", args->out, "Model file to write; its checkpoint is OUT with extension .ckpt")
          ->required()
          ->check(checks::output_file());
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
      cmd->add_flag("--resume", args->resume,
                    "Continue from the checkpoint next to --out (same data, teacher, seed and config; a larger "
                    "--epochs continues the run); without one, start afresh");
      cmd->callback([args] { run(*args); });
    }};

}  // namespace
}  // namespace iaplan::app
