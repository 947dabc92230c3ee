// iaplan counterfactual through the binary: bad input is refused with exit 2 and a message naming it, and a
// small run writes its tables, identically for any number of workers (real SUMO, headless).
#include "app/cli_helpers.hpp"
#include "iaplan/common/files.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

using namespace iaplan::test;

namespace {

const std::string kConfig = std::string(IAPLAN_CONFIG_DIR) + "/default.yaml";
const std::string kTeacher = std::string(IAPLAN_SOURCE_DIR) + "/models/teacher.pt";
const std::string kNoPlan = std::string(IAPLAN_SOURCE_DIR) + "/models/no_plan.pt";

std::string counterfactual(const std::string& scenes, const std::string& out, const std::string& extra = "") {
  return "counterfactual --config " + kConfig + " --model teacher=" + kTeacher + " --scenes " + scenes + " --out " +
         out + " --quiet " + extra;
}

}  // namespace

TEST(CounterfactualCli, BadSceneCountIsRefusedNamingTheOption) {
  ScratchDir dir;
  for (const std::string bad : {"0", "-3", "abc", "2.5", "''"}) {
    const auto r = run_iaplan(counterfactual(bad, dir / "out"));
    EXPECT_EQ(r.exit_code, 2) << bad << ": " << r.output;
    EXPECT_NE(r.output.find("--scenes"), std::string::npos) << bad << ": " << r.output;
    EXPECT_FALSE(std::filesystem::exists(dir / "out")) << bad;
  }
}

TEST(CounterfactualCli, MissingOrUnusableModelFileIsRefusedNamingIt) {
  ScratchDir dir;
  const std::string missing = dir / "no_such_model.pt";
  auto r = run_iaplan("counterfactual --config " + kConfig + " --model mine=" + missing + " --scenes 1 --out " +
                      dir / "out");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find(missing), std::string::npos) << r.output;
  const std::string garbage = dir / "garbage.pt";
  write_text(garbage, "not a model");
  r = run_iaplan("counterfactual --config " + kConfig + " --model mine=" + garbage + " --scenes 1 --out " +
                 dir / "out");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find(garbage), std::string::npos) << r.output;
  // `cv` is the baseline that is always scored.
  r = run_iaplan("counterfactual --config " + kConfig + " --model cv=" + kTeacher + " --scenes 1 --out " + dir / "out");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("'cv'"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "out"));
}

TEST(CounterfactualCli, ExistingOutputDirectoryIsRefusedWithoutOverwrite) {
  ScratchDir dir;
  std::filesystem::create_directories(dir / "out");
  write_text(dir / "out/keep.txt", "mine");
  const auto r = run_iaplan(counterfactual("1", dir / "out"));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find(dir / "out"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("--overwrite"), std::string::npos) << r.output;
  EXPECT_EQ(slurp(dir / "out/keep.txt"), "mine");
  EXPECT_FALSE(std::filesystem::exists(dir / "out/summary.md"));
}

TEST(CounterfactualCli, SmallRunWritesItsTablesAndWorkersDoNotChangeThem) {
  ScratchDir dir;
  const std::string models = " --model no_plan=" + kNoPlan;
  const auto one = run_iaplan(counterfactual("2", dir / "a", "--jobs 1" + models));
  ASSERT_EQ(one.exit_code, 0) << one.output;
  const auto two = run_iaplan(counterfactual("2", dir / "b", "--jobs 2" + models));
  ASSERT_EQ(two.exit_code, 0) << two.output;
  const auto a = tree(dir / "a");
  EXPECT_EQ(a, tree(dir / "b"));
  // branches.csv, summary.md, summary.json, manifest.json, branches/{meta.json,samples.f32}; no part files left
  ASSERT_EQ(a.size(), 6u);

  const auto summary = nlohmann::json::parse(a.at("summary.json"));
  EXPECT_EQ(summary["scenes"]["ok"], 2);
  for (const char* model : {"teacher", "no_plan", "cv"}) {
    const auto& m = summary["models"][model];
    EXPECT_GT(m["candidates"]["ade_m"]["n"].get<int>(), 20) << model;
    EXPECT_GT(m["candidates"]["ade_m"]["mean"].get<double>(), 0.0) << model;
    EXPECT_EQ(m["worst_plans"].size(), 3u) << model;
    EXPECT_TRUE(m["by_kind"].contains("lane_change")) << model;
  }
  // The baselines ignore the plan: their predicted plan differences are 0 (no_plan: up to float rounding) and
  // r is reported as undefined, with the reason, not as 0.
  for (const char* model : {"no_plan", "cv"}) {
    EXPECT_TRUE(summary["models"][model]["sensitivity"]["pearson_r"].is_null()) << model;
    EXPECT_TRUE(summary["models"][model]["sensitivity"]["undefined_reason"].is_string()) << model;
    EXPECT_LT(summary["models"][model]["sensitivity"]["max_predicted_difference_m"].get<double>(), 1e-3) << model;
  }
  EXPECT_EQ(summary["models"]["cv"]["sensitivity"]["max_predicted_difference_m"].get<double>(), 0.0);
  EXPECT_TRUE(summary["models"]["teacher"]["sensitivity"]["pearson_r"].is_number());
  EXPECT_GT(summary["models"]["teacher"]["sensitivity"]["max_predicted_difference_m"].get<double>(), 0.0);
  // The two regression slopes (predicted on true, true on predicted) multiply to r²; the baselines have neither.
  const auto& ts = summary["models"]["teacher"]["sensitivity"];
  EXPECT_NEAR(ts["slope"].get<double>() * ts["calibration_slope"].get<double>(),
              ts["pearson_r"].get<double>() * ts["pearson_r"].get<double>(), 1e-9);
  EXPECT_GT(ts["calibration_slope"].get<double>(), 0.0);
  EXPECT_TRUE(summary["models"]["cv"]["sensitivity"]["calibration_slope"].is_null());
  EXPECT_NE(a.at("summary.md").find("| slope | calibration slope |"), std::string::npos);
  // The pairs by the kinds of their plans add up to all pairs.
  int by_kind = 0;
  for (const auto& [name, entry] : summary["models"]["teacher"]["sensitivity"]["by_pair_kind"].items()) {
    by_kind += entry["pairs"].get<int>();
  }
  EXPECT_EQ(by_kind, summary["models"]["teacher"]["sensitivity"]["pairs"].get<int>());
  EXPECT_TRUE(summary["models"]["teacher"]["sensitivity"]["by_pair_kind"].contains("lane_change+lane_keep"));

  const auto manifest = nlohmann::json::parse(a.at("manifest.json"));
  EXPECT_EQ(manifest["models"]["teacher"]["checksum"], iaplan::fnv1a_hex(slurp(kTeacher)));
  EXPECT_EQ(manifest["seed"], 1);
  EXPECT_EQ(manifest["scenes"].size(), 2u);
  // One CSV row per (scene, plan, model) of the scored scenes, plus the header.
  const std::string& csv = a.at("branches.csv");
  const long rows = std::count(csv.begin(), csv.end(), '\n') - 1;
  EXPECT_EQ(rows, 3 * summary["branches"]["ok"].get<int>());
  // Every plan of a scene has its own description (the tables group by it): e.g. the two braking plans.
  std::set<std::string> keys;
  std::istringstream lines(csv.substr(csv.find('\n') + 1));
  for (std::string line; std::getline(lines, line);) {
    std::vector<std::string> cells;
    std::istringstream cols(line);
    for (std::string cell; std::getline(cols, cell, ',');) cells.push_back(cell);
    ASSERT_GE(cells.size(), 8u) << line;
    EXPECT_TRUE(keys.insert(cells[0] + "|" + cells[6] + "|" + cells[7]).second) << "duplicate plan: " << line;
  }
  EXPECT_NE(a.at("summary.md").find("| teacher |"), std::string::npos);

  // --overwrite replaces the results; a different seed gives different scenes.
  const auto again = run_iaplan(counterfactual("2", dir / "a", "--overwrite --seed 7" + models));
  ASSERT_EQ(again.exit_code, 0) << again.output;
  EXPECT_NE(slurp(dir / "a/branches.csv"), csv);
}

// summary.md says in how many scenes some candidate moved the target (by more than the responsive threshold, the
// largest true_difference_to_driven_m of a scene's branches in branches.csv), and warns when few did. With the
// scripted AV the scenes do not depend on any model: of the default config's first 8 scenes (its seed), 5 answer.
TEST(CounterfactualCli, SummarySaysInHowManyScenesTheTargetAnswersThePlanAndWarnsWhenFewDo) {
  ScratchDir dir;
  for (const std::string policy : {"scripted", "pipeline"}) {
    const std::string out = dir / policy;
    const auto r = run_iaplan(counterfactual("8", out, "--jobs 2 --policy " + policy));
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const auto summary = nlohmann::json::parse(slurp(out + "/summary.json"));
    const double threshold = summary["responsive_threshold_m"].get<double>();
    // Per scene, the largest true difference of its scored branches (the cv rows: one per branch).
    std::map<std::string, double> largest;
    const std::string csv = slurp(out + "/branches.csv");
    std::istringstream lines(csv);
    std::string header;
    std::getline(lines, header);
    std::vector<std::string> names;
    {
      std::istringstream cols(header);
      for (std::string c; std::getline(cols, c, ',');) names.push_back(c);
    }
    const auto column = [&](const std::string& name) {
      return static_cast<std::size_t>(std::find(names.begin(), names.end(), name) - names.begin());
    };
    const std::size_t scene = column("scene"), model = column("model"), status = column("status"),
                      diff = column("true_difference_to_driven_m");
    ASSERT_LT(diff, names.size()) << header;
    for (std::string line; std::getline(lines, line);) {
      std::vector<std::string> cells;
      std::istringstream cols(line);
      for (std::string c; std::getline(cols, c, ',');) cells.push_back(c);
      if (cells.at(model) != "cv" || cells.at(status) != "ok") continue;
      double& d = largest[cells.at(scene)];
      d = std::max(d, std::stod(cells.at(diff)));
    }
    int answering = 0;
    for (const auto& [s, d] : largest) answering += d > threshold ? 1 : 0;
    const int scenes = summary["scenes"]["ok"].get<int>();
    ASSERT_EQ(scenes, 8) << policy;
    if (policy == "scripted") EXPECT_EQ(answering, 5);
    const std::string md = slurp(out + "/summary.md");
    EXPECT_NE(md.find("in " + std::to_string(answering) + " of 8 scenes"), std::string::npos) << policy << "\n" << md;
    const bool few = answering < 0.15 * scenes;
    EXPECT_EQ(md.find("Few scenes answer the plan") != std::string::npos, few) << policy << "\n" << md;
    EXPECT_EQ(md.find("`--policy scripted` gives scenes") != std::string::npos, few && policy == "pipeline")
        << policy << "\n"
        << md;
  }
}

TEST(CounterfactualCli, SigtermThenResumeGivesTheUninterruptedTables) {
  ScratchDir dir;
  ASSERT_EQ(run_iaplan(counterfactual("8", dir / "whole", "--jobs 2")).exit_code, 0);
  const pid_t pid = start_iaplan(counterfactual("8", dir / "cut", "--jobs 2"), dir / "cut.log");
  // A scene is finished when its part record (.parts/sceneK.json) is there; its branch records (.f32) come
  // first, so the part files are not all finished scenes.
  const auto finished_scenes = [&] {
    int n = 0;
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator(dir / "cut/.parts", ec)) {
      n += e.path().extension() == ".json" ? 1 : 0;
    }
    return n;
  };
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (finished_scenes() < 2 && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ::kill(pid, SIGTERM);
  EXPECT_EQ(wait_exit_code(pid), 143) << slurp(dir / "cut.log");
  EXPECT_NE(slurp(dir / "cut.log").find("--resume"), std::string::npos) << slurp(dir / "cut.log");
  EXPECT_FALSE(std::filesystem::exists(dir / "cut/summary.json"));
  EXPECT_LT(finished_scenes(), 8) << "the run was not interrupted";
  const auto other = run_iaplan(counterfactual("8", dir / "cut", "--resume --seed 9"));
  EXPECT_EQ(other.exit_code, 2) << other.output;
  EXPECT_NE(other.output.find("seed: 1 there, 9 in this run"), std::string::npos) << other.output;
  const auto resumed = run_iaplan(counterfactual("8", dir / "cut", "--jobs 2 --resume"));
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("scenes scored and kept"), std::string::npos) << resumed.output;
  auto cut = tree(dir / "cut");
  cut.erase("../cut.log");
  EXPECT_EQ(cut, tree(dir / "whole"));
}

TEST(CounterfactualCli, CompareScoresModelsOnTheBranchesAsTheCounterfactualRunDid) {
  // The branches/ data set of a counterfactual run, scored by compare-predictors --counterfactual: the what-if
  // ADE/FDE and plan sensitivity of the teacher and of constant velocity are the ones the counterfactual run
  // computed itself (two implementations, one from SUMO's paths, one from the written records).
  ScratchDir dir;
  const auto cf = run_iaplan(counterfactual("2", dir / "cf", "--jobs 1 --model no_plan=" + kNoPlan));
  ASSERT_EQ(cf.exit_code, 0) << cf.output;
  const auto summary = nlohmann::json::parse(slurp(dir / "cf/summary.json"));
  const std::string branches = dir / "cf/branches";
  const auto cmp = run_iaplan("compare-predictors --teacher " + kTeacher + " --student-data " + branches + " --test " +
                              branches + " --student-sizes all --networks hai --seeds 1 --epochs 1" +
                              " --counterfactual " + (dir / "cf") + " --out " + (dir / "cmp"));
  ASSERT_EQ(cmp.exit_code, 0) << cmp.output;
  const auto table = nlohmann::json::parse(slurp(dir / "cmp/table.json"));
  std::map<std::string, nlohmann::json> scores;
  for (const auto& m : table["models"]) scores[m["network"].get<std::string>()] = m["scores"];
  for (const char* model : {"teacher", "cv"}) {
    const auto& c = summary["models"][model]["candidates"];
    EXPECT_NEAR(scores[model]["cf_ade_m"].get<double>(), c["ade_m"]["mean"].get<double>(), 1e-3) << model;
    EXPECT_NEAR(scores[model]["cf_fde_m"].get<double>(), c["fde_m"]["mean"].get<double>(), 1e-3) << model;
  }
  EXPECT_NEAR(scores["teacher"]["cf_sensitivity_r"].get<double>(),
              summary["models"]["teacher"]["sensitivity"]["pearson_r"].get<double>(), 1e-3);
  EXPECT_FALSE(scores["cv"].contains("cf_sensitivity_r"));  // constant velocity ignores the plan
  EXPECT_TRUE(scores["hai"].contains("cf_ade_m"));
  EXPECT_NE(slurp(dir / "cmp/table.md").find("plan sensitivity r"), std::string::npos);
  // A folder that is neither a counterfactual run nor a data set is refused, naming it.
  const auto bad = run_iaplan("compare-predictors --teacher " + kTeacher + " --student-data " + branches + " --test " +
                              branches + " --student-sizes all --networks hai --seeds 1 --epochs 1" +
                              " --counterfactual " + (dir / "cmp/logs") + " --out " + (dir / "cmp2"));
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_NE(bad.output.find("--counterfactual " + (dir / "cmp/logs")), std::string::npos) << bad.output;
}
