// BM_PredictorForward/<K>: one batched prediction for K candidate plans with the default architecture on
// one thread (the planner's per-cycle call), through predict_many's Eigen network.
// BM_PredictorForwardTorch/<K>: the same through libtorch's ops (predict_many_torch), the baseline.
// BM_PredictorForwardScenes/<M>, BM_PredictorForwardScenesTorch/<M>: M scenes × 32 plans in one call.
// BM_SceneEncoderForward/<M>, BM_SceneEncoderForwardTorch/<M>: the same with the scene encoder
// (predictor.neighbours: 8) and every scene holding 8 neighbours (issue 20: 32 plans × 3 HDVs ≤ 2 ms); the
// pairwise rows above are its baseline in the same run.
// Reports; asserts nothing about time.
#include "iaplan/predict/dataset.hpp"
#include "iaplan/predict/transformer_predictor.hpp"

#include <benchmark/benchmark.h>

#include <memory>
#include <string>
#include <vector>

namespace {

using namespace iaplan;

/// An untrained default predictor, `scenes` scenes of a synthetic episode and K plans around the ego's future.
struct Workload {
  std::unique_ptr<predict::TransformerPredictor> predictor;
  std::vector<PredictionScene> scenes;
  std::vector<PlanPath> plans;
};

Workload make_workload(int scenes, int k, int neighbours = 0) {
  predict::SyntheticOptions options;
  options.episodes = 1;
  const predict::Dataset data = predict::make_synthetic_dataset(options);
  Workload w;
  predict::PredictorConfig config;
  config.neighbours = neighbours;
  w.predictor = predict::TransformerPredictor::create_untrained(config, 1, /*threads=*/1);
  for (int m = 0; m < scenes; ++m) {
    PredictionScene scene = predict::scene_of(data, 5 + 7 * m);
    const RoadState& target = scene.hdv_history.back();
    for (int n = 0; n < neighbours; ++n) {  // ahead and behind in the own and both adjacent lanes, all observed
      for (int t = 0; t < kHistoryPoints; ++t) {
        const double back = (kHistoryPoints - 1 - t) * kPredictorStep_s;
        scene.neighbours[n].history[t] = {
            target.s_m + (n % 2 == 0 ? 1.0 : -1.0) * (15.0 + 5.0 * n) - target.vs_mps * back,
            target.d_m + 3.5 * ((n / 2) % 3 - 1), target.vs_mps, 0.0};
        scene.neighbours[n].valid[t] = true;
      }
    }
    w.scenes.push_back(scene);
  }
  for (int i = 0; i < k; ++i) {
    PlanPath p = predict::ego_future_of(data, 5);
    for (int t = 0; t < kHorizonPoints; ++t) p[t].d_m += 0.1 * i * (t + 1) / kHorizonPoints;
    w.plans.push_back(p);
  }
  return w;
}

/// Times predict_many (or predict_many_torch) on the workload; an error skips the benchmark.
void run(benchmark::State& state, const Workload& w, bool torch_path) {
  const auto k = static_cast<int>(w.plans.size());
  for (auto _ : state) {
    const std::vector<PredictionResult> results =
        torch_path ? w.predictor->predict_many_torch(w.scenes, w.plans) : w.predictor->predict_many(w.scenes, w.plans);
    for (const PredictionResult& r : results) {
      if (!r.ok() || static_cast<int>(r.hdv.size()) != k) {
        state.SkipWithError(("prediction failed: " + r.message).c_str());
        return;
      }
    }
    benchmark::DoNotOptimize(results.data());
  }
  state.SetItemsProcessed(state.iterations() * k * static_cast<int>(w.scenes.size()));
}

void BM_PredictorForward(benchmark::State& state) {
  run(state, make_workload(1, static_cast<int>(state.range(0))), false);
}
void BM_PredictorForwardTorch(benchmark::State& state) {
  run(state, make_workload(1, static_cast<int>(state.range(0))), true);
}
void BM_PredictorForwardScenes(benchmark::State& state) {
  run(state, make_workload(static_cast<int>(state.range(0)), 32), false);
}
void BM_PredictorForwardScenesTorch(benchmark::State& state) {
  run(state, make_workload(static_cast<int>(state.range(0)), 32), true);
}
void BM_SceneEncoderForward(benchmark::State& state) {
  run(state, make_workload(static_cast<int>(state.range(0)), 32, 8), false);
}
void BM_SceneEncoderForwardTorch(benchmark::State& state) {
  run(state, make_workload(static_cast<int>(state.range(0)), 32, 8), true);
}
BENCHMARK(BM_PredictorForward)->Arg(1)->Arg(8)->Arg(32)->Arg(64)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_PredictorForwardTorch)->Arg(1)->Arg(8)->Arg(32)->Arg(64)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_PredictorForwardScenes)->Arg(1)->Arg(3)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_PredictorForwardScenesTorch)->Arg(1)->Arg(3)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SceneEncoderForward)->Arg(1)->Arg(3)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SceneEncoderForwardTorch)->Arg(1)->Arg(3)->Unit(benchmark::kMicrosecond);

}  // namespace
