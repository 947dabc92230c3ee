// Co-simulation benchmarks: our driver's overhead over SUMO on the HDV-only (hdv_hdv) encounter.
#include "iaplan/common/files.hpp"
#include "iaplan/sim/episode.hpp"

#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <unistd.h>

namespace {

using Clock = std::chrono::steady_clock;

iaplan::sim::SimConfig hdv_config(int background) {
  iaplan::sim::SimConfig c;
  c.scenario.sumocfg = std::string(IAPLAN_SCENARIO_DIR) + "/highway3/highway_high.sumocfg";
  c.scenario.duration_s = 20.0;
  c.encounter.mode = "hdv_hdv";
  c.background.vehicles = background;
  c.background.min_spacing_m = 20.0;
  c.background.clear_zone_m = 20.0;
  c.background.span_m = 400.0;
  return c;
}

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// One full episode through our driver (load, insert, observe, log, collision checks, close).
void BM_CoSimEpisode(benchmark::State& state) {
  const auto config = hdv_config(static_cast<int>(state.range(0)));
  int index = 0;
  long rows = 0;
  for (auto _ : state) {
    const auto r = iaplan::sim::run_episode(config, index++ % 50, nullptr);
    if (r.status != iaplan::sim::EpisodeStatus::kOk) {
      state.SkipWithError(r.reason.c_str());
      break;
    }
    rows += static_cast<long>(r.rows.size());
  }
  state.counters["episodes_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["vehicle_rows_per_s"] = benchmark::Counter(static_cast<double>(rows), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_CoSimEpisode)->Arg(0)->Arg(10)->Arg(40)->Unit(benchmark::kMillisecond);

// The ratio the issue asks for, measured in one run on the same episodes: our driver vs (a) SUMO stepped
// bare through libsumo with the same vehicles and lane-change requests, (b) the plain `sumo` binary on a
// route file with the same initial conditions (process start included).
void BM_CoSimDriverOverhead(benchmark::State& state) {
  const auto config = hdv_config(static_cast<int>(state.range(0)));
  constexpr int kEpisodes = 20;
  const auto dir = std::filesystem::temp_directory_path() / ("iaplan_bench_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::vector<std::string> route_files;
  for (int i = 0; i < kEpisodes; ++i) {
    route_files.push_back((dir / ("ep" + std::to_string(i) + ".rou.xml")).string());
    iaplan::write_file_atomic(route_files.back(), iaplan::sim::episode_routes_xml(config, i));
  }
  double driver_s = 0.0;
  double bare_s = 0.0;
  double binary_s = 0.0;
  for (auto _ : state) {
    auto t0 = Clock::now();
    for (int i = 0; i < kEpisodes; ++i) {
      benchmark::DoNotOptimize(iaplan::sim::run_episode(config, i, nullptr).rows.size());
    }
    driver_s += seconds_since(t0);
    t0 = Clock::now();
    for (int i = 0; i < kEpisodes; ++i) {
      benchmark::DoNotOptimize(iaplan::sim::run_bare_episode(config, i));
    }
    bare_s += seconds_since(t0);
    t0 = Clock::now();
    for (int i = 0; i < kEpisodes; ++i) {
      const std::string cmd = "SUMO_HOME=/usr/share/sumo sumo -c " + config.scenario.sumocfg + " -r " + route_files[i] +
                              " --end 20 --step-length 0.1 --no-step-log true --no-warnings true "
                              "--duration-log.disable true --collision.action warn > /dev/null 2>&1";
      if (std::system(cmd.c_str()) != 0) {
        state.SkipWithError("the sumo binary failed");
        break;
      }
    }
    binary_s += seconds_since(t0);
  }
  std::filesystem::remove_all(dir);
  state.counters["driver_ms_per_episode"] = 1e3 * driver_s / (kEpisodes * static_cast<double>(state.iterations()));
  state.counters["bare_libsumo_ms_per_episode"] = 1e3 * bare_s / (kEpisodes * static_cast<double>(state.iterations()));
  state.counters["sumo_binary_ms_per_episode"] = 1e3 * binary_s / (kEpisodes * static_cast<double>(state.iterations()));
  state.counters["ratio_vs_bare_libsumo"] = driver_s / bare_s;
  state.counters["ratio_vs_sumo_binary"] = driver_s / binary_s;
}
BENCHMARK(BM_CoSimDriverOverhead)->Arg(0)->Arg(10)->Arg(40)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace
