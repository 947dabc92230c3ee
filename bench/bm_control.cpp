// MPC benchmarks: one MPC solve per iteration along a recorded closed loop on the nonlinear plant (so warm
// starts see realistic consecutive problems): a 3.5 m / 4.5 s lane change at 20 m/s on a straight road
// (BM_MpcSolve...), the curved road of sumo_scenarios/curved2 (90° left, R = 500 m) at 22 m/s from 2 s
// before the curve (BM_MpcCurve...), and a tight left arc (R = 150 m at 25 m/s, 4.2 m/s² lateral, from a
// straight start; BM_MpcArc...), where half the soft constraints sit near their bounds. Each with the default
// linearisation along the reference and, in the ...Current variants, about the current state. The default
// backend is the dense interior point; the ...Ipopt variants are the same runs with `mpc.solver: ipopt`, the
// baseline of the same binary and run. Reports the median, p99 and max of the individual solve times, the
// mean solver iteration count (`iters`; dense: 0 when the unconstrained minimiser is feasible), and the
// recorded closed loop's RMS distance to the reference point of the same time (episode_rms_mm) as counters.
#include "iaplan/control/mpc.hpp"

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <tuple>
#include <utility>
#include <vector>

namespace {

using iaplan::control::Linearization;
using iaplan::control::MpcConfig;
using iaplan::control::MpcController;
using iaplan::control::MpcResult;
using iaplan::control::MpcSolver;
using iaplan::control::ReferenceSample;
using iaplan::vehicle::State;
using iaplan::vehicle::VehicleParams;

double lane_change_y(double t) {
  const double tau = std::clamp((t - 1.0) / 4.5, 0.0, 1.0);
  return 3.5 * tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau);
}

std::vector<ReferenceSample> lane_change_reference(double now) {
  std::vector<ReferenceSample> ref;
  for (int i = 0; i <= 60; ++i) {
    const double t = now + 0.1 * i;
    ref.push_back({0.1 * i, 20.0 * t, lane_change_y(t), 20.0});
  }
  return ref;
}

// sumo_scenarios/curved2's centre line: 200 m along +x, a 90° left arc of radius 500 m, then along +y.
constexpr double kPi = 3.14159265358979323846;
constexpr double kCurveStart_m = 200.0;
constexpr double kCurveRadius_m = 500.0;
constexpr double kCurveSpeed_mps = 22.0;
constexpr double kCurveS0_m = kCurveStart_m - 2.0 * kCurveSpeed_mps;

ReferenceSample curve_sample(double t_from_now, double s) {
  const double arc = 0.5 * kPi * kCurveRadius_m;
  if (s <= kCurveStart_m) {
    return {t_from_now, s, 0.0, kCurveSpeed_mps, 0.0};
  }
  if (s <= kCurveStart_m + arc) {
    const double a = (s - kCurveStart_m) / kCurveRadius_m;
    return {t_from_now, kCurveStart_m + kCurveRadius_m * std::sin(a), kCurveRadius_m * (1.0 - std::cos(a)),
            kCurveSpeed_mps, a};
  }
  return {t_from_now, kCurveStart_m + kCurveRadius_m, kCurveRadius_m + s - kCurveStart_m - arc, kCurveSpeed_mps,
          0.5 * kPi};
}

std::vector<ReferenceSample> curve_reference(double now) {
  std::vector<ReferenceSample> ref;
  for (int i = 0; i <= 50; ++i) {
    ref.push_back(curve_sample(0.1 * i, kCurveS0_m + kCurveSpeed_mps * (now + 0.1 * i)));
  }
  return ref;
}

// A left arc of R = 150 m from the origin, heading +x, at 25 m/s.
constexpr double kArcRadius_m = 150.0;
constexpr double kArcSpeed_mps = 25.0;

std::vector<ReferenceSample> arc_reference(double now) {
  std::vector<ReferenceSample> ref;
  for (int i = 0; i <= 50; ++i) {
    const double a = kArcSpeed_mps * (now + 0.1 * i) / kArcRadius_m;
    ref.push_back({0.1 * i, kArcRadius_m * std::sin(a), kArcRadius_m * (1.0 - std::cos(a)), kArcSpeed_mps, a});
  }
  return ref;
}

enum class Road { kStraightLaneChange, kCurve, kArc };

struct Episode {
  std::vector<State> states;
  std::vector<std::vector<ReferenceSample>> references;
  double rms_error_m = 0.0;
};

// The closed loop of the controller being measured (same road, same linearisation), recorded once.
const Episode& episode(Road road, Linearization linearization, MpcSolver solver) {
  static std::map<std::tuple<Road, Linearization, MpcSolver>, Episode> episodes;
  Episode& out = episodes[{road, linearization, solver}];
  if (!out.states.empty()) {
    return out;
  }
  MpcConfig cfg;
  cfg.solver = solver;
  cfg.linearization = linearization;
  const VehicleParams p;
  MpcController mpc(cfg, p);
  State s;
  int steps = 80;
  if (road == Road::kCurve) {
    steps = 100;  // 2 s straight, 8 s on the arc
    s.x_m = kCurveS0_m;
    s.vx_mps = kCurveSpeed_mps;
  } else if (road == Road::kArc) {
    steps = 100;
    s.vx_mps = kArcSpeed_mps;
  } else {
    s.vx_mps = 20.0;
  }
  double sum_sq = 0.0;
  for (int k = 0; k < steps; ++k) {
    out.states.push_back(s);
    const double now = 0.1 * k;
    out.references.push_back(road == Road::kCurve ? curve_reference(now)
                             : road == Road::kArc ? arc_reference(now)
                                                  : lane_change_reference(now));
    s = iaplan::vehicle::step_plant(s, mpc.solve(s, out.references.back()).command, 0.1, p);
    const ReferenceSample& next = out.references.back()[1];  // the reference point 0.1 s on
    sum_sq += (s.x_m - next.x_m) * (s.x_m - next.x_m) + (s.y_m - next.y_m) * (s.y_m - next.y_m);
  }
  out.rms_error_m = std::sqrt(sum_sq / steps);
  return out;
}

void report(benchmark::State& state, std::vector<double>& times_s, double iterations, const Episode& episode) {
  state.counters["episode_rms_mm"] = 1e3 * episode.rms_error_m;
  if (times_s.empty()) {
    return;
  }
  std::sort(times_s.begin(), times_s.end());
  const auto pick = [&](double q) {
    return times_s[std::min(times_s.size() - 1, static_cast<std::size_t>(std::lround(q * (times_s.size() - 1))))];
  };
  state.counters["median_us"] = pick(0.5) * 1e6;
  state.counters["p99_us"] = pick(0.99) * 1e6;
  state.counters["max_us"] = times_s.back() * 1e6;
  state.counters["iters"] = iterations / times_s.size();
}

void run(benchmark::State& state, Road road, bool warm, Linearization linearization,
         MpcSolver solver = MpcSolver::kDense) {
  MpcConfig cfg;
  cfg.horizon_steps = static_cast<int>(state.range(0));
  cfg.warm_start = warm;
  cfg.solver = solver;
  cfg.linearization = linearization;
  const Episode& ep = episode(road, linearization, solver);
  MpcController mpc(cfg, VehicleParams{});
  std::vector<double> times;
  double iterations = 0.0;
  std::size_t k = 0;
  mpc.solve(ep.states[0], ep.references[0]);  // first solve of the episode: not a warm one
  k = 1;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    const MpcResult r = mpc.solve(ep.states[k], ep.references[k]);
    times.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    iterations += r.iterations;
    if (!r.ok()) {
      state.SkipWithError("MPC solve failed");
      break;
    }
    benchmark::DoNotOptimize(r.command);
    if (++k == ep.states.size()) {
      state.PauseTiming();
      mpc.reset();
      mpc.solve(ep.states[0], ep.references[0]);
      k = 1;
      state.ResumeTiming();
    }
  }
  report(state, times, iterations, ep);
}

constexpr Road kStraight = Road::kStraightLaneChange;
constexpr Road kCurve = Road::kCurve;
constexpr Road kArc = Road::kArc;
constexpr Linearization kReference = Linearization::kReference;
constexpr Linearization kCurrent = Linearization::kCurrent;

void BM_MpcSolveWarm(benchmark::State& state) { run(state, kStraight, true, kReference); }
void BM_MpcSolveCold(benchmark::State& state) { run(state, kStraight, false, kReference); }
void BM_MpcSolveWarmCurrent(benchmark::State& state) { run(state, kStraight, true, kCurrent); }
void BM_MpcCurveWarm(benchmark::State& state) { run(state, kCurve, true, kReference); }
void BM_MpcCurveCold(benchmark::State& state) { run(state, kCurve, false, kReference); }
void BM_MpcCurveWarmCurrent(benchmark::State& state) { run(state, kCurve, true, kCurrent); }
void BM_MpcArcWarm(benchmark::State& state) { run(state, kArc, true, kReference); }
void BM_MpcArcWarmCurrent(benchmark::State& state) { run(state, kArc, true, kCurrent); }
constexpr MpcSolver kIpopt = MpcSolver::kIpopt;
void BM_MpcSolveWarmIpopt(benchmark::State& state) { run(state, kStraight, true, kReference, kIpopt); }
void BM_MpcSolveColdIpopt(benchmark::State& state) { run(state, kStraight, false, kReference, kIpopt); }
void BM_MpcCurveWarmIpopt(benchmark::State& state) { run(state, kCurve, true, kReference, kIpopt); }
void BM_MpcArcWarmIpopt(benchmark::State& state) { run(state, kArc, true, kReference, kIpopt); }

BENCHMARK(BM_MpcSolveWarm)->Arg(10)->Arg(20)->Arg(40)->Unit(benchmark::kMicrosecond)->MinTime(2.0);
BENCHMARK(BM_MpcSolveCold)->Arg(10)->Arg(20)->Arg(40)->Unit(benchmark::kMicrosecond)->MinTime(2.0);
BENCHMARK(BM_MpcSolveWarmCurrent)->Arg(20)->Unit(benchmark::kMicrosecond)->MinTime(2.0);
BENCHMARK(BM_MpcCurveWarm)->Arg(10)->Arg(20)->Arg(40)->Unit(benchmark::kMicrosecond)->MinTime(2.0);
BENCHMARK(BM_MpcCurveCold)->Arg(20)->Unit(benchmark::kMicrosecond)->MinTime(2.0);
BENCHMARK(BM_MpcCurveWarmCurrent)->Arg(10)->Arg(20)->Arg(40)->Unit(benchmark::kMicrosecond)->MinTime(2.0);
BENCHMARK(BM_MpcArcWarm)->Arg(20)->Unit(benchmark::kMicrosecond)->MinTime(2.0);
BENCHMARK(BM_MpcArcWarmCurrent)->Arg(20)->Unit(benchmark::kMicrosecond)->MinTime(2.0);
BENCHMARK(BM_MpcSolveWarmIpopt)->Arg(20)->Unit(benchmark::kMicrosecond)->MinTime(2.0);
BENCHMARK(BM_MpcSolveColdIpopt)->Arg(20)->Unit(benchmark::kMicrosecond)->MinTime(2.0);
BENCHMARK(BM_MpcCurveWarmIpopt)->Arg(20)->Unit(benchmark::kMicrosecond)->MinTime(2.0);
BENCHMARK(BM_MpcArcWarmIpopt)->Arg(20)->Unit(benchmark::kMicrosecond)->MinTime(2.0);

}  // namespace
