// Closed-loop benchmark: whole AV–HDV episodes in SUMO with the AV driven by the predictor–TOPSIS–MPC pipeline,
// everything as configs/default.yaml sets it for `iaplan simulate` (highway_high, 20 s episodes of 0.1 s,
// swap or merge drawn per episode; the shipped teacher with its calibration within the interaction range,
// constant velocity beyond; the default planner and MPC, no wall clock in any decision). One iteration is one
// episode (SUMO load, insertion, 200 steps, close);
// episode indices 0–9 of the config's seed, the same in every variant. Torch on one thread.
//
// Counters: real_time_factor = simulated time / wall time over the run's episodes (target ≥ 50);
// real_time_factor_cpu = simulated time / the process's CPU time (what a machine without competing load would
// give; on a loaded machine the wall time includes waiting for a core); the policy's share of the wall time
// and its mean time per step; per episode the MPC fallbacks and the mean MPC solve time; collisions.
// BM_ClosedLoopEpisode uses the config's linearisation (along the reference) and QP backend (dense),
// BM_ClosedLoopEpisodeCurrent linearises about the current state, BM_ClosedLoopEpisodeIpopt solves with Ipopt
// (the baseline in the same run).
#include "iaplan/common/error.hpp"
#include "iaplan/config/reader.hpp"
#include "iaplan/control/mpc.hpp"
#include "iaplan/pipeline/pipeline_policy.hpp"
#include "iaplan/pipeline/predictors.hpp"
#include "iaplan/plan/planner.hpp"
#include "iaplan/sim/episode.hpp"
#include "iaplan/sim/sim_config.hpp"

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <map>
#include <memory>
#include <optional>
#include <string>

namespace {

using Clock = std::chrono::steady_clock;
using iaplan::control::Linearization;

// The sections of configs/default.yaml a pipeline episode needs (what `iaplan simulate` reads for them).
struct ClosedLoopConfig {
  iaplan::sim::SimConfig sim;
  iaplan::pipeline::PipelineConfig pipeline;
  iaplan::plan::PlannerConfig planner;
  iaplan::control::MpcConfig mpc;
  std::map<std::string, iaplan::pipeline::PredictorFiles> predictors;
};

// Empty optional and the errors in `what` when the config does not load.
std::optional<ClosedLoopConfig> load_default_config(std::string& what) {
  using namespace iaplan;
  const std::string dir = std::string(IAPLAN_SOURCE_DIR) + "/configs";
  auto doc = config::Document::from_file(dir + "/default.yaml");
  auto root = doc.root();
  ClosedLoopConfig c;
  sim::load(root, c.sim, dir);
  pipeline::load(root.section("pipeline"), c.pipeline);
  plan::load(root.section("planner"), c.planner);
  control::load(root.section("mpc"), c.mpc);
  c.predictors = pipeline::load_predictor_files(root.section("predictors"), dir);
  c.sim.metrics.safe_distance_m = c.planner.safe_distance_m;  // as the application does
  // Only the sections above are read, so unknown-key checks (Document::finish) would flag the others.
  for (const std::string& e : doc.errors()) {
    what += e + "; ";
  }
  if (!what.empty() || c.predictors.count(c.pipeline.predictor) == 0 || c.predictors.count("cv") == 0) {
    what += "configs/default.yaml: no usable pipeline config";
    return std::nullopt;
  }
  return c;
}

double process_cpu_s() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// Times every step of the wrapped policy.
class TimedPolicy final : public iaplan::sim::AvPolicy {
 public:
  explicit TimedPolicy(iaplan::sim::AvPolicy& inner) : inner_(inner) {}
  void reset() override { inner_.reset(); }
  iaplan::sim::AvCommand step(const iaplan::sim::AvObservation& observation) override {
    const auto t0 = Clock::now();
    iaplan::sim::AvCommand cmd = inner_.step(observation);
    seconds += std::chrono::duration<double>(Clock::now() - t0).count();
    ++steps;
    return cmd;
  }
  double seconds = 0.0;
  long steps = 0;

 private:
  iaplan::sim::AvPolicy& inner_;
};

void run(benchmark::State& state, std::optional<Linearization> linearization,
         std::optional<iaplan::control::MpcSolver> solver = std::nullopt) {
  using namespace iaplan;
  std::string what;
  std::optional<ClosedLoopConfig> c;
  try {
    c = load_default_config(what);
  } catch (const InputError& e) {
    what = e.what();
  }
  if (!c) {
    state.SkipWithError(what.c_str());
    return;
  }
  if (linearization) {
    c->mpc.linearization = *linearization;
  }
  if (solver) {
    c->mpc.solver = *solver;
  }
  std::unique_ptr<pipeline::PipelinePolicy> policy;
  try {
    policy = std::make_unique<pipeline::PipelinePolicy>(
        c->pipeline, c->planner, c->mpc, c->sim.vehicle,
        pipeline::load_predictor(c->pipeline.predictor, c->predictors.at(c->pipeline.predictor), /*threads=*/1),
        pipeline::load_predictor("cv", c->predictors.at("cv")));
  } catch (const InputError& e) {
    state.SkipWithError(e.what());
    return;
  }
  TimedPolicy timed(*policy);
  int index = 0;
  double simulated_s = 0.0;
  double wall_s = 0.0;
  double cpu_s = 0.0;
  double solve_time_sum_s = 0.0;
  long mpc_fallbacks = 0;
  long collisions = 0;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    const double cpu0 = process_cpu_s();
    const sim::EpisodeResult r = sim::run_episode(c->sim, index++, &timed);
    cpu_s += process_cpu_s() - cpu0;
    wall_s += std::chrono::duration<double>(Clock::now() - t0).count();
    if (r.status != sim::EpisodeStatus::kOk) {
      state.SkipWithError(r.reason.c_str());
      break;
    }
    simulated_s += r.simulated_s;
    solve_time_sum_s += r.timing.mpc_solves > 0 ? r.timing.mpc_solve_s / r.timing.mpc_solves : 0.0;
    mpc_fallbacks += r.metrics.mpc_fallbacks;
    collisions += r.metrics.collision ? 1 : 0;
  }
  const double episodes = std::max(1.0, static_cast<double>(index));
  state.counters["real_time_factor"] = wall_s > 0.0 ? simulated_s / wall_s : 0.0;
  state.counters["real_time_factor_cpu"] = cpu_s > 0.0 ? simulated_s / cpu_s : 0.0;
  state.counters["policy_share"] = wall_s > 0.0 ? timed.seconds / wall_s : 0.0;
  state.counters["policy_ms_per_step"] = timed.steps > 0 ? 1e3 * timed.seconds / static_cast<double>(timed.steps) : 0.0;
  state.counters["mpc_solve_ms"] = 1e3 * solve_time_sum_s / episodes;
  state.counters["mpc_fallbacks"] = static_cast<double>(mpc_fallbacks) / episodes;
  state.counters["collisions"] = static_cast<double>(collisions);
}

void BM_ClosedLoopEpisode(benchmark::State& state) { run(state, std::nullopt); }
void BM_ClosedLoopEpisodeCurrent(benchmark::State& state) { run(state, Linearization::kCurrent); }
void BM_ClosedLoopEpisodeIpopt(benchmark::State& state) {
  run(state, std::nullopt, iaplan::control::MpcSolver::kIpopt);
}

BENCHMARK(BM_ClosedLoopEpisode)->Unit(benchmark::kMillisecond)->Iterations(10);
BENCHMARK(BM_ClosedLoopEpisodeCurrent)->Unit(benchmark::kMillisecond)->Iterations(10);
BENCHMARK(BM_ClosedLoopEpisodeIpopt)->Unit(benchmark::kMillisecond)->Iterations(10);

}  // namespace
