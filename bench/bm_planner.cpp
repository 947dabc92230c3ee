// Planner benchmark: one full planning cycle (generation, constant-velocity prediction, constraints with
// error ellipses, indicators, TOPSIS, world reference) for about K candidates against one HDV (the paper's
// AV–HDV encounter) with per-step error ellipses. The candidate
// grid is n_speeds × (1 lane keep + n_delays lane changes) + 1 braking fallback; the exact count is reported.
#include "iaplan/plan/constant_velocity_predictor.hpp"
#include "iaplan/plan/planner.hpp"
#include "iaplan/uq/calibration.hpp"

#include <benchmark/benchmark.h>

namespace {

using namespace iaplan;
using namespace iaplan::plan;

PredictionScene scene_with_hdv(double s, double d, double vs) {
  PredictionScene scene;
  for (int i = 0; i < kHistoryPoints; ++i) {
    const double t = (i - (kHistoryPoints - 1)) * kPredictorStep_s;
    scene.hdv_history[i] = {s + vs * t, d, vs, 0.0};
    scene.hdv_history_valid[i] = true;
    scene.av_history_valid[i] = true;
  }
  return scene;
}

void BM_PlannerCycle(benchmark::State& state) {
  const int k = static_cast<int>(state.range(0));
  // K − 1 regular candidates ≈ n_speeds × (1 + n_delays).
  int n_delays = k <= 8 ? 1 : (k <= 32 ? 3 : 7);
  int n_speeds = (k - 1 + n_delays) / (1 + n_delays);
  PlannerConfig cfg;
  cfg.target_speed_offsets_mps.clear();
  for (int i = 0; i < n_speeds; ++i) {
    cfg.target_speed_offsets_mps.push_back(-6.0 + 12.0 * i / std::max(1, n_speeds - 1));
  }
  cfg.start_delays_s.clear();
  for (int i = 0; i < n_delays; ++i) {
    cfg.start_delays_s.push_back(0.5 * i);
  }
  PlannerInput in;
  in.av = {0.0, 1.75, 20.0, 0.0};
  in.current_lane_centre_d_m = 1.75;
  in.target_lane_centres_d_m = {5.25};
  in.speed_limit_mps = 33.0;
  in.origin_arc_length_m = 100.0;
  in.hdvs.push_back({scene_with_hdv(-20.0, 5.25, 22.0)});  // the paper's encounter: one HDV, target lane
  std::vector<Covariance2> cov;
  for (int i = 0; i < kHorizonPoints; ++i) {
    const double t = (i + 1) * kPredictorStep_s;
    cov.push_back({0.1 + 0.2 * t * t, 0.0, 0.01 + 0.02 * t * t});
  }
  const ConstantVelocityPredictor predictor(uq::gaussian_regions(cov, 0.95));
  const ReferenceLine line = ReferenceLine::straight({0.0, 0.0}, 0.0, 2000.0);
  const vehicle::VehicleParams vehicle;
  int candidates = 0;
  for (auto _ : state) {
    const PlannerResult r = plan_cycle(in, predictor, line, cfg, vehicle);
    if (r.chosen < 0 || r.reference.empty()) {
      state.SkipWithError("planner returned no reference");
      break;
    }
    candidates = static_cast<int>(r.candidates.size());
    benchmark::DoNotOptimize(r.reference.data());
  }
  state.counters["candidates"] = candidates;
}

BENCHMARK(BM_PlannerCycle)->Arg(8)->Arg(32)->Arg(128)->Unit(benchmark::kMicrosecond);

}  // namespace
