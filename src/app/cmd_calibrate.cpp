// iaplan calibrate / coverage: the predictor's calibrated 95 % error regions (DESIGN.md §7) and their
// empirical coverage on held-out data and on the closed loop's own logs.
#include "app/command_registry.hpp"
#include "iaplan/common/error.hpp"
#include "iaplan/common/files.hpp"
#include "iaplan/pipeline/calibration_data.hpp"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace iaplan::app {
namespace {

pipeline::PredictorFiles files_of(const std::string& model, const std::string& calibration) {
  pipeline::PredictorFiles files;
  files.model = model == "cv" ? "" : model;
  files.calibration = calibration;
  return files;
}

nlohmann::json report_json(const uq::CoverageReport& r) {
  return {{"samples", r.samples},
          {"inside_fraction", r.inside_fraction},
          {"whole_trajectory", r.whole_trajectory},
          {"area_m2", r.area_m2},
          {"mean_area_m2", r.mean_area_m2}};
}

void write_reports(const std::vector<std::pair<std::string, uq::CoverageReport>>& reports, const std::string& title,
                   const std::string& out) {
  const std::string md = "# " + title + "\n\n" + pipeline::coverage_markdown(reports);
  std::cout << md;
  if (!out.empty()) {
    nlohmann::json j = nlohmann::json::object();
    for (const auto& [name, r] : reports) {
      j[name] = report_json(r);
    }
    write_file_atomic(out, md);
    write_file_atomic(out + ".json", j.dump(1) + "\n");
  }
}

struct CalibrateArgs {
  std::string model;
  std::string data;
  std::vector<std::string> logs;
  std::string out;
  std::string method = "conformal_per_step";
  std::string bias = "shift_centre";
  double confidence = 0.95;
  std::vector<double> speed_limit_edges_mps;
};

/// Error i of `errors` scored against the calibration's regions for speed_limit_mps[i] (its class, or the
/// pooled ones).
uq::CoverageReport coverage_by_speed(const std::vector<uq::TrajectoryError>& errors,
                                     const std::vector<double>& speed_limit_mps, const uq::Calibration& calibration) {
  const ErrorRegions regions = uq::error_regions(calibration);
  std::vector<std::vector<StepUncertainty>> sets =
      regions.classes.empty() ? std::vector<std::vector<StepUncertainty>>{regions.pooled} : regions.classes;
  std::vector<int> set_of(errors.size(), 0);
  for (std::size_t i = 0; i < errors.size(); ++i) {
    set_of[i] = regions.speed_class(speed_limit_mps[i]);
  }
  return uq::coverage(errors, sets, set_of);
}

const CommandRegistration calibrate_command{
    "calibrate", [](CLI::App& app) {
      auto args = std::make_shared<CalibrateArgs>();
      auto* cmd = app.add_subcommand(
          "calibrate",
          "Calibrate a predictor's per-step error regions on a data set it has not seen (split-conformal)");
      cmd->add_option("--model", args->model, "model file, or cv for constant velocity")->required();
      cmd->add_option("--data", args->data, "calibration data set (not the model's training data)");
      cmd->add_option("--logs", args->logs,
                      "instead of --data: the closed loop's own logs, a pipeline run directory of generate or "
                      "experiment (runs/CLASS/VARIANT), best with pipeline.log_predictions: interactive; "
                      "repeatable (e.g. one per speed class)");
      cmd->add_option("--out", args->out, "calibration file to write (JSON)")->required();
      cmd->add_option("--method", args->method, "conformal_per_step (default), gaussian_per_step or paper_single");
      cmd->add_option("--bias", args->bias, "shift_centre (default) or in_radius");
      cmd->add_option("--confidence", args->confidence, "coverage the regions aim at (default 0.95)");
      cmd->add_option("--speed-limit-edges", args->speed_limit_edges_mps,
                      "speed classes: ascending edges [m/s] of the speed limit of the HDV's lane where it is at the "
                      "prediction instant, each class with its own regions (a Mondrian calibration; e.g. "
                      "--speed-limit-edges 25); default: one pooled fit")
          ->delimiter(',');
      cmd->callback([args] {
        if (!(args->confidence > 0.0 && args->confidence < 1.0)) {
          throw InputError("--confidence: " + std::to_string(args->confidence) + " is not in (0, 1)");
        }
        uq::CalibrationOptions options;
        options.method = uq::parse_calibration_method(args->method, "--method");
        options.bias = uq::parse_bias_handling(args->bias, "--bias");
        options.confidence = args->confidence;
        uq::check_speed_edges(args->speed_limit_edges_mps, "--speed-limit-edges");
        options.speed_limit_edges_mps = args->speed_limit_edges_mps;
        if (args->data.empty() == args->logs.empty()) {
          throw InputError("calibrate: give exactly one of --data DIR or --logs RUN_DIR (repeatable)");
        }
        const pipeline::PredictorFiles files = files_of(args->model, "");
        uq::Calibration c;
        if (!args->data.empty()) {
          c = pipeline::calibrate(files, predict::read_dataset(args->data), options);
        } else {
          c = pipeline::calibrate_on_logs(files, {args->logs.begin(), args->logs.end()}, options);
        }
        write_file_atomic(args->out, uq::to_json(c));
        std::fprintf(stderr, "[iaplan] calibrated %s on %lld + %lld windows of %s (%s, %s) -> %s\n",
                     c.predictor.c_str(), static_cast<long long>(c.samples_fit),
                     static_cast<long long>(c.samples_quantile), c.data_source.c_str(), to_string(options.method),
                     to_string(options.bias), args->out.c_str());
        for (const uq::SpeedClassCalibration& sc : c.speed_classes) {
          std::fprintf(stderr, "[iaplan]   speed class [%g, %g) m/s: %lld + %lld windows\n", sc.min_speed_limit_mps,
                       sc.max_speed_limit_mps, static_cast<long long>(sc.samples_fit),
                       static_cast<long long>(sc.samples_quantile));
        }
      });
    }};

struct CoverageArgs {
  std::string model = "cv";
  std::string calibration;
  std::string data;
  std::string logs;
  std::string out;
};

const CommandRegistration coverage_command{
    "coverage", [](CLI::App& app) {
      auto args = std::make_shared<CoverageArgs>();
      auto* cmd = app.add_subcommand("coverage",
                                     "Per-step coverage of calibrated error regions: on a held-out data set "
                                     "(--data with --model and --calibration) or on closed-loop logs (--logs)");
      cmd->add_option("--model", args->model, "model file, or cv (default) for constant velocity");
      cmd->add_option("--calibration", args->calibration,
                      "calibration file of that model (with --logs: its regions instead of the logged ones, on the "
                      "logged predictions of --model)");
      cmd->add_option("--data", args->data, "held-out data set");
      cmd->add_option("--logs", args->logs, "run directory of a pipeline run (generate/experiment --policy pipeline)");
      cmd->add_option("--out", args->out, "Markdown report to write (and OUT.json)");
      cmd->callback([args] {
        if (args->data.empty() == args->logs.empty()) {
          throw InputError("coverage: give exactly one of --data (with --calibration) or --logs");
        }
        std::vector<std::pair<std::string, uq::CoverageReport>> reports;
        if (!args->data.empty()) {
          if (args->calibration.empty()) {
            throw InputError("coverage --data: --calibration FILE is required");
          }
          const pipeline::PredictorFiles files = files_of(args->model, args->calibration);
          const uq::Calibration c = pipeline::read_matching_calibration(args->model, files);
          const predict::Dataset data = predict::read_dataset(args->data);
          const pipeline::DatasetErrors errors = pipeline::prediction_errors(files, data);
          reports.emplace_back(c.predictor, coverage_by_speed(errors.errors, errors.speed_limit_mps, c));
          write_reports(reports, "Coverage of " + args->calibration + " on " + args->data, args->out);
        } else {
          // With --calibration: that calibration's regions on the logged errors of --model's predictions (a
          // refit judged on logs it did not make; the closed loop's own answer needs a run with it).
          const pipeline::PredictorFiles files = files_of(args->model, args->calibration);
          const std::string logged_name = files.model.empty()
                                              ? std::string("constant_velocity")
                                              : "transformer:" + std::filesystem::path(files.model).filename().string();
          std::optional<uq::Calibration> calibration;
          if (!args->calibration.empty()) {
            calibration = pipeline::read_matching_calibration(args->model, files);
          }
          for (const auto& [name, logged] : pipeline::closed_loop_errors(args->logs)) {
            if (!calibration) {
              reports.emplace_back(name, uq::coverage(logged.errors, logged.region_sets, logged.region_of));
            } else if (name == logged_name) {
              reports.emplace_back(name, coverage_by_speed(logged.errors, logged.speed_limit_mps, *calibration));
            }
          }
          if (reports.empty()) {
            throw InputError("coverage --logs: '" + args->logs +
                             "' holds no prediction logs with error regions (run the pipeline policy with "
                             "planner.use_uncertainty)");
          }
          write_reports(reports, "Closed-loop coverage in " + args->logs, args->out);
        }
      });
    }};

}  // namespace
}  // namespace iaplan::app
