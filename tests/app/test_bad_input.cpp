// Bad input files through the real binary, one input class per test: configs, scenarios, episode logs,
// datasets and NGSIM files (command-line values: test_cli_errors.cpp; model files: tests/predict/
// test_model_file.cpp). Each case exits 2, names the file and the key, line, record or value and what was
// expected, and leaves a pre-existing output exactly as it was.
#include "app/cli_helpers.hpp"

#include "iaplan/common/files.hpp"
#include "iaplan/common/road.hpp"
#include "iaplan/data/episode_csv.hpp"
#include "iaplan/data/run_output.hpp"

#include <nlohmann/json.hpp>

#include <vector>

using namespace iaplan;
using namespace iaplan::test;
namespace fs = std::filesystem;

namespace {

const std::string kConfig = std::string(IAPLAN_CONFIG_DIR) + "/default.yaml";
const std::string kScenarios = std::string(IAPLAN_SOURCE_DIR) + "/tests/data/scenarios";

/// Runs `args`, expects exit 2 and every one of `messages` in the output, and that `keep` (a file or a
/// directory tree) is byte for byte what it was before.
void expect_rejected(const std::string& args, const std::vector<std::string>& messages, const fs::path& keep) {
  const auto before = fs::is_directory(keep) ? tree(keep) : std::map<std::string, std::string>{{"", slurp(keep)}};
  ASSERT_FALSE(before.empty());
  const CommandResult r = run_iaplan(args);
  EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.output;
  for (const auto& m : messages) {
    EXPECT_NE(r.output.find(m), std::string::npos) << "expected: " << m << "\n" << args << "\n" << r.output;
  }
  const auto after = fs::is_directory(keep) ? tree(keep) : std::map<std::string, std::string>{{"", slurp(keep)}};
  EXPECT_EQ(before, after) << args << ": " << keep << " changed";
}

/// A hand-written run directory (what `iaplan generate` writes): a 10 s two-vehicle episode on a straight
/// 2-lane road, its manifest with the log's checksum, road.json.
struct RunDir {
  fs::path dir;
  std::string csv;

  explicit RunDir(fs::path where) : dir(std::move(where)) {
    std::vector<VehicleRecord> rows;
    for (int k = 1; k <= 100; ++k) {
      for (const auto& [id, role, y, x0] :
           {std::tuple{kEgoId, Role::kAv, 1.75, 100.0}, std::tuple{kTargetId, Role::kHdv, 5.25, 90.0}}) {
        VehicleRecord r;
        r.time_s = 0.1 * k;
        r.vehicle_id = id;
        r.role = role;
        r.x_m = x0 + 2.5 * k;
        r.y_m = y;
        r.vx_mps = 25.0;
        r.lane_index = y < 3.5 ? 0 : 1;
        r.length_m = 4.5;
        r.width_m = 1.8;
        rows.push_back(r);
      }
    }
    RoadGeometry road;
    road.reference = ReferenceLine({{0, 0}, {1000, 0}});
    road.lanes = {{0, 3.5, 1.75, 30.0}, {1, 3.5, 5.25, 30.0}};
    write_file_atomic(dir / "road.json", road.to_json());
    set_log(data::episode_csv(rows));
  }
  fs::path log() const { return data::episode_csv_path(dir, "ep000000"); }
  /// Writes the episode log and, unless `keep_checksum`, a manifest whose checksum matches it (a writer
  /// that produced bad content, rather than a file damaged afterwards).
  void set_log(const std::string& text, bool keep_checksum = false) {
    write_file_atomic(log(), text);
    if (keep_checksum) {
      return;
    }
    csv = text;
    data::Manifest m;
    m.info.command = "generate";
    m.info.config_hash = "0";
    m.info.scenario = "road.sumocfg";
    m.info.mode = "hdv_hdv";
    m.info.sumo_version = "1.15.0";
    m.info.episodes_requested = 1;
    data::EpisodeEntry e;
    e.name = "ep000000";
    e.status = "ok";
    e.checksum = fnv1a_hex(text);
    m.episodes.push_back(e);
    write_file_atomic(dir / "manifest.json", m.to_json());
  }
};

/// `text` with line `n` (1-based) replaced by `line`.
std::string with_line(const std::string& text, int n, const std::string& line) {
  std::size_t begin = 0;
  for (int i = 1; i < n; ++i) begin = text.find('\n', begin) + 1;
  const std::size_t end = text.find('\n', begin);
  return text.substr(0, begin) + line + text.substr(end);
}

/// `text` with cell `column` (0-based) of line `n` replaced by `value`.
std::string with_cell(const std::string& text, int n, int column, const std::string& value) {
  std::size_t begin = 0;
  for (int i = 1; i < n; ++i) begin = text.find('\n', begin) + 1;
  std::string line = text.substr(begin, text.find('\n', begin) - begin);
  std::size_t cell = 0;
  for (int c = 0; c < column; ++c) cell = line.find(',', cell) + 1;
  line.replace(cell, line.find(',', cell) - cell, value);
  return with_line(text, n, line);
}

}  // namespace

TEST(BadInput, ConfigErrorsInEverySectionAreReportedTogether) {
  ScratchDir dir;
  const std::string out = dir / "run";
  write_text(dir / "run/manifest.json", "{\"a run\": \"that must survive\"}\n");
  const std::string cfg = dir / "all.yaml";
  write_text(cfg,
             "planner:\n  lane_change_times_s: [4.5, -1]\nmpc:\n  weight_vx: fast\ntune_mpc:\n"
             "  max_evaluations: 0\npredictor:\n  model_dim: 100000\ntraining:\n  batch_size: 1.5\n"
             "vehicle:\n  mass_kg: .nan\nscripted_polcy:\n  lane_change_time_s: 4\ndriver:\n"
             "  car_following_model: IDM\nbackground:\n  speed_changes:\n    brake_probability: 1.5\n");
  expect_rejected("generate --config " + cfg + " --episodes 2 --out " + out,
                  {"invalid configuration (9 errors):", cfg + ":2: key 'planner.lane_change_times_s[1]': value '-1'",
                   cfg + ":4: key 'mpc.weight_vx': value 'fast': expected a number",
                   cfg + ":6: key 'tune_mpc.max_evaluations': value '0'",
                   cfg + ":8: key 'predictor.model_dim': value '100000': expected an integer in [4, 1024]",
                   cfg + ":10: key 'training.batch_size': value '1.5': expected an integer in [1, 65536]",
                   cfg + ":12: key 'vehicle.mass_kg': value '.nan'", cfg + ":13: key 'scripted_polcy': unknown key",
                   cfg + ":16: key 'driver.car_following_model': value 'IDM': expected one of Krauss, EIDM",
                   cfg + ":19: key 'background.speed_changes.brake_probability': value '1.5'"},
                  out);
  write_text(cfg, "seed: 1\nscenario:\n  duration_s: [1, 2\n");
  expect_rejected("tune-mpc --config " + cfg, {cfg + ":4: not valid YAML"}, cfg);
  write_text(cfg, "- seed: 1\n- mpc: {}\n");
  expect_rejected("simulate --config " + cfg + " --out " + out,
                  {cfg + ": expected a mapping of keys at the top level, found a list"}, out);
}

TEST(BadInput, ScenariosThatCannotHostTheEncounterAreNamed) {
  ScratchDir dir;
  const std::string out = dir / "run";
  write_text(dir / "run/manifest.json", "{\"a run\": \"that must survive\"}\n");
  const std::string run = "generate --config " + kConfig + " --episodes 2 --out " + out + " --scenario " + kScenarios;
  expect_rejected(run + "/one_lane.sumocfg",
                  {"scenario '" + kScenarios +
                   "/one_lane.sumocfg': the route's road has 1 lane(s); "
                   "the lane-exchange encounter needs at least 2"},
                  out);
  expect_rejected(run + "/no_route.sumocfg",
                  {"scenario '" + kScenarios +
                   "/no_route.sumocfg': scenario defines no route (expected a route "
                   "with id 'main')"},
                  out);
  expect_rejected(run + "/not_xml.sumocfg", {"scenario '" + kScenarios + "/not_xml.sumocfg' cannot be loaded by SUMO"},
                  out);
  const std::string cfg = dir / "c.yaml";
  write_text(cfg, "scenario:\n  sumocfg: nowhere.sumocfg\n");  // relative to the config file
  expect_rejected("simulate --config " + cfg + " --out " + out,
                  {"scenario file '" + dir.path().string() + "/nowhere.sumocfg' does not exist"}, out);
}

TEST(BadInput, EpisodeLogsNameFileLineAndColumn) {
  ScratchDir dir;
  RunDir run(dir.path() / "run");
  const std::string good = run.csv;
  // A dataset from the intact run, to be kept by every failing run below.
  const CommandResult ok = run_iaplan("dataset --logs " + dir / "run" + " --out " + dir / "ds");
  ASSERT_EQ(ok.exit_code, 0) << ok.output;
  ASSERT_NE(ok.output.find("dataset: 10 samples from 1 episodes"), std::string::npos) << ok.output;
  const std::string dataset = "dataset --logs " + dir / "run" + " --out " + dir / "ds";
  const std::string log = run.log().string();

  // Cut at a line boundary after the run: parses, but the manifest's checksum does not match.
  run.set_log(good.substr(0, good.find('\n', good.size() / 2) + 1), /*keep_checksum=*/true);
  expect_rejected(dataset,
                  {log + ": checksum ", " does not match " + fnv1a_hex(good) + " in " + dir / "run/manifest.json",
                   "(the log was truncated or modified after the run wrote it)"},
                  dir / "ds");
  // Cut in the middle of line 80 by the writer itself.
  std::size_t end_of_line_80 = 0;
  for (int line = 0; line < 80; ++line) {
    end_of_line_80 = good.find('\n', end_of_line_80 + 1);
    ASSERT_NE(end_of_line_80, std::string::npos) << "the run's log has fewer than 80 lines";
  }
  const std::string cut = good.substr(0, end_of_line_80 - 20);
  const int last_line = static_cast<int>(std::count(cut.begin(), cut.end(), '\n')) + 1;
  run.set_log(cut);
  expect_rejected(
      dataset,
      {log + ":" + std::to_string(last_line) + ": expected 26 columns as in the header, found ", "(truncated line?)"},
      dir / "ds");
  run.set_log(with_line(good, 1, "time_s,vehicle_id,role,x,y_m"));
  expect_rejected(dataset, {log + ":1: column 4 'x' is not an episode-log column"}, dir / "ds");
  run.set_log(with_cell(good, 7, 5, "fast"));
  expect_rejected(dataset, {log + ":7: column 'vx_mps': 'fast' is not a number"}, dir / "ds");
  run.set_log(with_cell(good, 9, 4, "nan"));
  expect_rejected(dataset, {log + ":9: column 'y_m': 'nan' is not a finite number"}, dir / "ds");

  // The run's other files.
  run.set_log(good);
  write_text(dir / "run/road.json", "{\"reference_line\": [[0, 0], [1000, 0]], \"lanes\": []}");
  expect_rejected(dataset, {dir / "run/road.json" + ": 'lanes' is empty"}, dir / "ds");
  auto manifest = nlohmann::json::parse(slurp(dir / "run/manifest.json"));
  manifest["episodes"][0]["name"] = "../../ep000000";
  write_text(dir / "run/manifest.json", manifest.dump());
  expect_rejected(dataset,
                  {dir / "run/manifest.json" + ": episodes[0]: key 'name': '../../ep000000' is not an episode name"},
                  dir / "ds");
}

TEST(BadInput, DatasetsNameFileKeyAndRecord) {
  ScratchDir dir;
  RunDir run(dir.path() / "run");
  ASSERT_EQ(run_iaplan("dataset --logs " + dir / "run" + " --out " + dir / "ds").exit_code, 0);
  const std::string meta = slurp(dir / "ds/meta.json");
  const std::string samples = slurp(dir / "ds/samples.f32");
  const std::string model = dir / "existing.pt";
  write_text(model, "a model that must survive");
  const std::string train = "train --data " + dir / "ds" + " --out " + model;
  const std::string meta_path = dir / "ds/meta.json";
  const std::string samples_path = dir / "ds/samples.f32";

  write_text(meta_path, meta.substr(0, meta.size() / 2));
  expect_rejected(train, {meta_path + ": not valid JSON"}, model);
  write_text(meta_path, meta);
  write_text(samples_path, samples.substr(0, samples.size() - 1000));
  expect_rejected(train,
                  {samples_path + ": size " + std::to_string(samples.size() - 1000) + " bytes, expected " +
                   std::to_string(samples.size()) + " (10 records of 1072 float32, as meta.json says)"},
                  model);
  auto j = nlohmann::json::parse(meta);
  j["samples"] = 9;
  write_text(meta_path, j.dump());
  write_text(samples_path, samples);
  expect_rejected(train, {meta_path + ": episodes[0]: key 'samples': expected an integer in [0, 9], found 10"}, model);
  j = nlohmann::json::parse(meta);
  j["samples"] = "10";
  write_text(meta_path, j.dump());
  expect_rejected(train, {meta_path + ": key 'samples': expected an integer in [0, 1099511627776], found \"10\""},
                  model);
  write_text(meta_path, meta);
  std::string nan_samples = samples;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(nan_samples.data() + (7 * 1072 + 3) * sizeof(float), &nan, sizeof nan);
  write_text(samples_path, nan_samples);
  expect_rejected(train, {samples_path + ": record 7 (episode 'ep000000'), field ego_history[0][3]: non-finite value"},
                  model);
}

TEST(BadInput, NgsimRowsNameLineColumnAndValue) {
  ScratchDir dir;
  const std::string header =
      "Vehicle_ID,Frame_ID,Total_Frames,Global_Time,Local_X,Local_Y,Global_X,Global_Y,v_length,v_Width,v_Class,"
      "v_Vel,v_Acc,Lane_ID,Preceding,Following,Space_Headway,Time_Headway\n";
  const std::string good = "1,1,120,1118846979700,6,100,0,0,15,6,2,50,0,1,0,0,0,0\n";
  const std::string in = dir / "us101.csv";
  write_text(dir / "out/manifest.json", "{\"an import\": \"that must survive\"}\n");
  const std::string import = "import-ngsim --in " + in + " --out " + dir / "out";
  struct Case {
    std::string row;
    std::string message;
  };
  for (const Case& c : std::vector<Case>{
           {"1,2,120,1118846979800,6,100", in + ":3: expected 18 columns, found 6"},
           {"1,2,120,1118846979800,6,1x0,0,0,15,6,2,50,0,1,0,0,0,0",
            in + ":3: column 'Local_Y': value '1x0' is not a number"},
           {"1,2,120,1118846979800,6,100,0,0,15,6,2,nan,0,1,0,0,0,0",
            in + ":3: column 'v_Vel': value 'nan' is not a number"},
           {"1,2,120,1118846979800,6,100,0,0,15,6,2,50,0,0,0,0,0,0",
            in + ":3: column 'Lane_ID': value '0' is not a lane number in [1, 100]"},
       }) {
    write_text(in, header + good + c.row + "\n");
    expect_rejected(import, {c.message}, dir / "out");
  }
}
