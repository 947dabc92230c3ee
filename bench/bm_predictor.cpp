// BM_PredictorForward/<K>: one batched prediction for K candidate plans with the default architecture on
// one thread (the planner's per-cycle call). Reports; asserts nothing about time.
#include "iaplan/predict/dataset.hpp"
#include "iaplan/predict/transformer_predictor.hpp"

#include <benchmark/benchmark.h>

namespace {

void BM_PredictorForward(benchmark::State& state) {
  using namespace iaplan;
  const auto k = static_cast<int>(state.range(0));
  predict::SyntheticOptions options;
  options.episodes = 1;
  const predict::Dataset data = predict::make_synthetic_dataset(options);
  auto predictor = predict::TransformerPredictor::create_untrained(predict::PredictorConfig{}, 1, /*threads=*/1);
  const PredictionScene scene = predict::scene_of(data, 5);
  std::vector<PlanPath> plans;
  for (int i = 0; i < k; ++i) {
    PlanPath p = predict::ego_future_of(data, 5);
    for (int t = 0; t < kHorizonPoints; ++t) p[t].d_m += 0.1 * i * (t + 1) / kHorizonPoints;
    plans.push_back(p);
  }
  for (auto _ : state) {
    const PredictionResult r = predictor->predict(scene, plans);
    if (!r.ok() || static_cast<int>(r.hdv.size()) != k) {
      state.SkipWithError(("prediction failed: " + r.message).c_str());
      break;
    }
    benchmark::DoNotOptimize(r.hdv.data());
  }
  state.SetItemsProcessed(state.iterations() * k);
}
BENCHMARK(BM_PredictorForward)->Arg(1)->Arg(8)->Arg(32)->Arg(64)->Unit(benchmark::kMicrosecond);

}  // namespace
