// iaplan tune-mpc: the paper's search for the MPC weights Q and R (Section IV-C) with NLopt on a reference
// lane change on the nonlinear plant. Reads the `vehicle:`, `mpc:` and `tune_mpc:` sections of --config (the
// whole file is validated, so configs/default.yaml works).
#include "iaplan/experiment/app_config.hpp"
#include "app/cli_checks.hpp"
#include "app/command_registry.hpp"

#include "iaplan/config/reader.hpp"
#include "iaplan/control/weight_search.hpp"
#include "iaplan/plan/planner.hpp"
#include "iaplan/vehicle/bicycle.hpp"

#include <cstdio>
#include <memory>
#include <string>

namespace iaplan::app {
namespace {

void run_tune_mpc(const std::string& path) {
  const experiment::AppConfig config = experiment::load_app_config(path);
  const vehicle::VehicleParams& vehicle = config.sim.vehicle;
  const control::MpcConfig& mpc = config.mpc;
  const control::WeightSearchConfig& search = config.tune_mpc;

  std::printf("tune-mpc: %s, %d evaluations max, speeds", search.algorithm.c_str(), search.max_evaluations);
  for (double v : search.speeds_mps) {
    std::printf(" %.1f", v);
  }
  std::printf(" m/s, lane change %.2f m in %.2f s\n\n", search.lane_change_offset_m, search.lane_change_time_s);
  const control::WeightSearchResult r = control::search_mpc_weights(mpc, vehicle, search);
  std::printf("%5s %11s %11s %11s %11s %11s %12s %9s %12s\n", "trial", "weight_vx", "weight_x", "weight_y", "weight_ax",
              "weight_steer", "rms_lat_m", "fallbacks", "objective");
  for (std::size_t i = 0; i < r.trials.size(); ++i) {
    const control::WeightTrial& t = r.trials[i];
    std::printf("%5zu %11.4g %11.4g %11.4g %11.4g %11.4g %12.5f %9d %12.6g%s\n", i, t.weight_vx, t.weight_x, t.weight_y,
                t.weight_ax, t.weight_steer, t.rms_lateral_error_m, t.fallbacks, t.objective,
                static_cast<int>(i) == r.best ? "  <- best" : "");
  }
  std::printf("\nsearch status: %s\n", r.status.c_str());
  if (r.best >= 0) {
    const control::WeightTrial& b = r.trials[r.best];
    std::printf("best weights (objective %.6g, trial %d; paste under mpc:):\n", b.objective, r.best);
    std::printf(
        "  weight_vx: %.6g      # [1/(m/s)^2]\n  weight_x: %.6g      # [1/m^2]\n"
        "  weight_y: %.6g      # [1/m^2]\n  weight_ax: %.6g      # [1/(m/s^2)^2]\n"
        "  weight_steer: %.6g      # [1/rad^2]\n",
        b.weight_vx, b.weight_x, b.weight_y, b.weight_ax, b.weight_steer);
  }
}

const CommandRegistration tune_mpc_command{
    "tune-mpc", [](CLI::App& app) {
      auto path = std::make_shared<std::string>();
      auto* cmd = app.add_subcommand("tune-mpc", "Search the MPC weights Q, R on a reference lane change (NLopt)");
      cmd->add_option("--config", *path, "YAML config with vehicle:, mpc: and tune_mpc: sections")
          ->required()
          ->check(checks::existing_file());
      cmd->callback([path] { run_tune_mpc(*path); });
    }};

}  // namespace
}  // namespace iaplan::app
