// MPC benchmarks: one MPC solve per iteration along a recorded closed-loop 3.5 m / 4.5 s lane change at
// 20 m/s on the nonlinear plant (so warm starts see realistic consecutive problems). Reports the median, p99
// and max of the individual solve times and the mean Ipopt iteration count as counters.
#include "iaplan/control/mpc.hpp"

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

namespace {

using iaplan::control::MpcConfig;
using iaplan::control::MpcController;
using iaplan::control::MpcResult;
using iaplan::control::ReferenceSample;
using iaplan::vehicle::State;
using iaplan::vehicle::VehicleParams;

double lane_change_y(double t) {
  const double tau = std::clamp((t - 1.0) / 4.5, 0.0, 1.0);
  return 3.5 * tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau);
}

std::vector<ReferenceSample> reference_at(double now) {
  std::vector<ReferenceSample> ref;
  for (int i = 0; i <= 60; ++i) {
    const double t = now + 0.1 * i;
    ref.push_back({0.1 * i, 20.0 * t, lane_change_y(t), 20.0});
  }
  return ref;
}

struct Episode {
  std::vector<State> states;
  std::vector<std::vector<ReferenceSample>> references;
};

const Episode& episode() {
  static const Episode e = [] {
    Episode out;
    MpcConfig cfg;
    cfg.deadline_s = 5.0;
    const VehicleParams p;
    MpcController mpc(cfg, p);
    State s;
    s.vx_mps = 20.0;
    for (int k = 0; k < 80; ++k) {
      out.states.push_back(s);
      out.references.push_back(reference_at(0.1 * k));
      s = iaplan::vehicle::step_plant(s, mpc.solve(s, out.references.back()).command, 0.1, p);
    }
    return out;
  }();
  return e;
}

void report(benchmark::State& state, std::vector<double>& times_s, double iterations) {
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
  state.counters["ipopt_iters"] = iterations / times_s.size();
}

void run(benchmark::State& state, bool warm) {
  MpcConfig cfg;
  cfg.horizon_steps = static_cast<int>(state.range(0));
  cfg.warm_start = warm;
  cfg.deadline_s = 1.0;
  const Episode& ep = episode();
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
  report(state, times, iterations);
}

void BM_MpcSolveWarm(benchmark::State& state) { run(state, true); }
void BM_MpcSolveCold(benchmark::State& state) { run(state, false); }

BENCHMARK(BM_MpcSolveWarm)->Arg(10)->Arg(20)->Arg(40)->Unit(benchmark::kMicrosecond)->MinTime(2.0);
BENCHMARK(BM_MpcSolveCold)->Arg(10)->Arg(20)->Arg(40)->Unit(benchmark::kMicrosecond)->MinTime(2.0);

}  // namespace
