#include "iaplan/control/weight_search.hpp"

#include "iaplan/config/reader.hpp"

#include <nlopt.hpp>

#include <algorithm>
#include <cmath>
#include <exception>

namespace iaplan::control {
namespace {

double quintic(double t, const WeightSearchConfig& s) {
  const double tau = std::clamp((t - s.start_time_s) / s.lane_change_time_s, 0.0, 1.0);
  return s.lane_change_offset_m * tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau);
}

std::vector<ReferenceSample> reference_at(double now, double speed, double horizon_s, const WeightSearchConfig& s) {
  std::vector<ReferenceSample> ref;
  const int n = static_cast<int>(std::ceil(horizon_s / 0.1)) + 2;
  for (int i = 0; i <= n; ++i) {
    const double t = now + 0.1 * i;
    ref.push_back({0.1 * i, speed * t, quintic(t, s), speed});
  }
  return ref;
}

struct SearchData {
  MpcConfig base;
  vehicle::VehicleParams vehicle;
  WeightSearchConfig search;
  WeightSearchResult* result = nullptr;
};

MpcConfig with_weights(const MpcConfig& base, const double* log10_w) {
  MpcConfig c = base;
  c.weight_vx = std::pow(10.0, log10_w[0]);
  c.weight_y = std::pow(10.0, log10_w[1]);
  c.weight_ax = std::pow(10.0, log10_w[2]);
  c.weight_steer = std::pow(10.0, log10_w[3]);
  return c;
}

WeightTrial evaluate(const MpcConfig& c, const vehicle::VehicleParams& vehicle, const WeightSearchConfig& s) {
  WeightTrial trial;
  trial.weight_vx = c.weight_vx;
  trial.weight_x = c.weight_x;
  trial.weight_y = c.weight_y;
  trial.weight_ax = c.weight_ax;
  trial.weight_steer = c.weight_steer;
  for (double v : s.speeds_mps) {
    const LaneChangeMetrics m = run_reference_lane_change(c, vehicle, s, v);
    trial.objective += m.rms_lateral_error_m * m.rms_lateral_error_m +
                       m.rms_longitudinal_error_m * m.rms_longitudinal_error_m +
                       s.effort_accel_weight * m.mean_accel_sq + s.effort_steer_rate_weight * m.mean_steer_rate_sq +
                       s.fallback_penalty * m.fallbacks;
    trial.rms_lateral_error_m += m.rms_lateral_error_m;
    trial.fallbacks += m.fallbacks;
  }
  const double n = static_cast<double>(s.speeds_mps.size());
  trial.objective /= n;
  trial.rms_lateral_error_m /= n;
  return trial;
}

double objective(unsigned n, const double* x, double* grad, void* data) {
  (void)n;
  (void)grad;  // derivative-free algorithms only
  auto* d = static_cast<SearchData*>(data);
  const WeightTrial t = evaluate(with_weights(d->base, x), d->vehicle, d->search);
  d->result->trials.push_back(t);
  return t.objective;
}

const char* describe(nlopt::result r) {
  switch (r) {
    case nlopt::SUCCESS:
      return "success";
    case nlopt::STOPVAL_REACHED:
      return "stopval reached";
    case nlopt::FTOL_REACHED:
      return "ftol reached";
    case nlopt::XTOL_REACHED:
      return "xtol reached";
    case nlopt::MAXEVAL_REACHED:
      return "max evaluations reached";
    case nlopt::MAXTIME_REACHED:
      return "max time reached";
    default:
      return "failed";
  }
}

}  // namespace

LaneChangeMetrics run_reference_lane_change(const MpcConfig& mpc_config, const vehicle::VehicleParams& vehicle,
                                            const WeightSearchConfig& s, double speed_mps) {
  MpcController mpc(mpc_config, vehicle);
  const double dt = mpc_config.step_s;
  const double horizon = mpc_config.horizon_steps * dt;
  vehicle::State x;
  x.vx_mps = speed_mps;
  LaneChangeMetrics m;
  double prev_steer = 0.0;
  double sum_y = 0.0;
  double sum_x = 0.0;
  const int steps = static_cast<int>(std::lround(s.duration_s / dt));
  for (int k = 0; k < steps; ++k) {
    const double t = k * dt;
    const MpcResult r = mpc.solve(x, reference_at(t, speed_mps, horizon, s));
    m.fallbacks += r.ok() ? 0 : 1;
    const double rate = (r.command.steer_rad - prev_steer) / dt;
    prev_steer = r.command.steer_rad;
    m.mean_accel_sq += r.command.ax_mps2 * r.command.ax_mps2;
    m.mean_steer_rate_sq += rate * rate;
    m.max_abs_steer_rad = std::max(m.max_abs_steer_rad, std::abs(r.command.steer_rad));
    x = vehicle::step_plant(x, r.command, dt, vehicle);
    const double ey = x.y_m - quintic(t + dt, s);
    const double ex = x.x_m - speed_mps * (t + dt);
    sum_y += ey * ey;
    sum_x += ex * ex;
  }
  m.steps = steps;
  if (steps > 0) {
    m.rms_lateral_error_m = std::sqrt(sum_y / steps);
    m.rms_longitudinal_error_m = std::sqrt(sum_x / steps);
    m.mean_accel_sq /= steps;
    m.mean_steer_rate_sq /= steps;
  }
  return m;
}

WeightSearchResult search_mpc_weights(const MpcConfig& start, const vehicle::VehicleParams& vehicle,
                                      const WeightSearchConfig& search) {
  WeightSearchResult result;
  SearchData data{start, vehicle, search, &result};
  std::vector<double> x = {std::log10(start.weight_vx), std::log10(start.weight_y), std::log10(start.weight_ax),
                           std::log10(start.weight_steer)};
  std::vector<double> lower(4);
  std::vector<double> upper(4);
  for (int i = 0; i < 4; ++i) {
    lower[i] = x[i] - search.log10_range;
    upper[i] = x[i] + search.log10_range;
  }
  // The starting weights are always the first trial, whatever the algorithm evaluates first.
  objective(4, x.data(), nullptr, &data);
  try {
    nlopt::opt opt(search.algorithm == "neldermead" ? nlopt::LN_NELDERMEAD : nlopt::LN_BOBYQA, 4);
    opt.set_lower_bounds(lower);
    opt.set_upper_bounds(upper);
    opt.set_min_objective(objective, &data);
    opt.set_maxeval(std::max(1, search.max_evaluations - 1));
    opt.set_xtol_abs(1e-3);
    opt.set_initial_step(0.25 * search.log10_range);
    double best = 0.0;
    result.status = describe(opt.optimize(x, best));
  } catch (const std::exception& e) {
    result.status = std::string("NLopt stopped: ") + e.what();
  }
  result.best = 0;
  for (std::size_t i = 1; i < result.trials.size(); ++i) {
    if (result.trials[i].objective < result.trials[result.best].objective) {
      result.best = static_cast<int>(i);
    }
  }
  return result;
}

void load(config::Section section, WeightSearchConfig& c) {
  using config::Range;
  section.read("speeds_mps", c.speeds_mps, Range::positive());
  section.read("lane_change_offset_m", c.lane_change_offset_m, Range::closed(-10.0, 10.0));
  section.read("lane_change_time_s", c.lane_change_time_s, Range::positive());
  section.read("start_time_s", c.start_time_s, Range::non_negative());
  section.read("duration_s", c.duration_s, Range::positive());
  section.read("effort_accel_weight", c.effort_accel_weight, Range::non_negative());
  section.read("effort_steer_rate_weight", c.effort_steer_rate_weight, Range::non_negative());
  section.read("fallback_penalty", c.fallback_penalty, Range::non_negative());
  section.read("algorithm", c.algorithm, {"bobyqa", "neldermead"});
  section.read("max_evaluations", c.max_evaluations, Range::closed(1, 10000));
  section.read("log10_range", c.log10_range, Range::positive());
  if (c.speeds_mps.empty()) {
    section.error("speeds_mps", "a non-empty list of speeds");
  }
}

}  // namespace iaplan::control
