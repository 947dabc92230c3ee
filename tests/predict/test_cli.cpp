// End-to-end runs of `iaplan synthetic-dataset`, `train` and `evaluate` through the real binary.
#include "iaplan/common/files.hpp"
#include "iaplan/config/reader.hpp"
#include "iaplan/predict/config.hpp"
#include "iaplan/predict/dataset.hpp"
#include "iaplan/predict/evaluation.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdlib>
#include <filesystem>
#include <sys/wait.h>

namespace fs = std::filesystem;
using namespace iaplan;

namespace {

struct CliRun {
  int exit_code = -1;
  std::string output;  // stdout + stderr
};

CliRun run(const std::string& args) {
  const fs::path log = fs::temp_directory_path() / ("iaplan_test_cli_" + std::to_string(::getpid()) + ".log");
  const std::string cmd = std::string(IAPLAN_BINARY) + " " + args + " > " + log.string() + " 2>&1";
  const int status = std::system(cmd.c_str());
  CliRun r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.output = read_file(log);
  fs::remove(log);
  return r;
}

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("iaplan_test_cli_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

}  // namespace

TEST_F(Cli, SyntheticTargetLeaderFlagWritesTheLeadersNeighbourSlot) {
  CliRun r = run("synthetic-dataset --out " + path("plain") + " --episodes 3 --stride 5 --seed 4");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = run("synthetic-dataset --out " + path("led") + " --episodes 3 --stride 5 --seed 4 --target-leader");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const predict::Dataset plain = predict::read_dataset(path("plain")), led = predict::read_dataset(path("led"));
  ASSERT_EQ(led.samples(), plain.samples());
  std::int64_t with_slot = 0;
  for (std::int64_t i = 0; i < led.samples(); ++i) {
    EXPECT_FALSE(predict::scene_of(plain, i).neighbours[0].present());
    with_slot += predict::scene_of(led, i).neighbours[0].present() ? 1 : 0;
  }
  EXPECT_GT(with_slot, 0);
}

TEST_F(Cli, TrainThenEvaluateWritesTheDocumentedJson) {
  CliRun r = run("synthetic-dataset --out " + path("data") + " --episodes 5 --stride 5 --duration 12 --seed 4");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  write_file_atomic(path("cfg.yaml"),
                    "predictor:\n  model_dim: 8  # [-]\n  feedforward_dim: 16\n  decoder_hidden: 16\n"
                    "training:\n  batch_size: 16\n  epochs: 5\n");
  r = run("train --stage teacher --data " + path("data") + " --out " + path("m.pt") + " --config " + path("cfg.yaml") +
          " --epochs 2 --seed 3");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("epoch   2/2"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("val ADE"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("ETA"), std::string::npos) << r.output;
  r = run("train --data " + path("data") + " --out " + path("n.pt") + " --config " + path("cfg.yaml") +
          " --epochs 1 --no-plan-input");
  ASSERT_EQ(r.exit_code, 0) << r.output;

  r = run("evaluate --model teacher=" + path("m.pt") + " --model ablation=" + path("n.pt") + " --data " + path("data") +
          " --json " + path("eval.json"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("| teacher |"), std::string::npos) << r.output;
  const auto json = nlohmann::json::parse(read_file(path("eval.json")));
  const predict::Dataset data = predict::read_dataset(path("data"));
  for (const char* name : {"teacher", "ablation", "constant_velocity", "constant_acceleration"}) {
    ASSERT_TRUE(json["models"].contains(name)) << name;
    const auto& m = json["models"][name];
    EXPECT_EQ(m["samples"].get<std::int64_t>(), data.samples());
    EXPECT_GT(m["ade_m"].get<double>(), 0.0);
    for (const char* key : {"ade_at_s", "fde_at_s", "rmse_at_s"}) EXPECT_EQ(m[key].size(), 5u) << key;
  }
  const auto baselines = predict::evaluate_baselines(data);
  EXPECT_NEAR(json["models"]["constant_velocity"]["ade_m"].get<double>(), baselines.rows[0].second.ade_m, 1e-9);
}

TEST_F(Cli, StudentStagesRunFromTheCommandLine) {
  ASSERT_EQ(run("synthetic-dataset --out " + path("hdv") + " --episodes 4 --stride 6 --duration 12").exit_code, 0);
  ASSERT_EQ(
      run("synthetic-dataset --kind av_hdv --out " + path("av") + " --episodes 4 --stride 6 --duration 12").exit_code,
      0);
  const std::string small = " --epochs 1 --seed 2";
  CliRun r = run("train --data " + path("hdv") + " --out " + path("t.pt") + small);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = run("train --stage hint --teacher " + path("t.pt") + " --data " + path("av") + " --out " + path("h.pt") + small);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("stage hint"), std::string::npos) << r.output;
  r = run("train --stage distill --teacher " + path("t.pt") + " --init " + path("h.pt") + " --data " + path("av") +
          " --out " + path("s.pt") + small);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = run("train --stage teacher --init " + path("t.pt") + " --data " + path("av") + " --out " + path("f.pt") + small);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = run("train --stage distill --data " + path("av") + " --out " + path("x.pt") + small);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--teacher"), std::string::npos) << r.output;
  // The named recipes.
  r = run("train --stage student --teacher " + path("t.pt") + " --data " + path("av") + " --out " + path("st.pt") +
          small);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("phase 2 (distill), from " + path("st.hint.pt")), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(path("st.pt")) && fs::exists(path("st.hint.pt")));
  for (const char* stage : {"ctf", "finetune"}) {
    r = run(std::string("train --stage ") + stage + " --teacher " + path("t.pt") + " --data " + path("av") + " --out " +
            path(std::string(stage) + ".pt") + small);
    ASSERT_EQ(r.exit_code, 0) << stage << r.output;
  }
  r = run("train --stage hai --data " + path("av") + " --out " + path("hai.pt") + small);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = run("train --stage finetune --data " + path("av") + " --out " + path("x.pt") + small);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("'finetune' needs a teacher model (--teacher)"), std::string::npos) << r.output;
  r = run("train --help");
  EXPECT_NE(r.output.find("student   hint, then distill"), std::string::npos) << r.output;
}

TEST_F(Cli, BadInputsExitTwoNamingTheCulprit) {
  write_file_atomic(path("bad.pt"), "not a model");
  ASSERT_EQ(run("synthetic-dataset --out " + path("data") + " --episodes 2 --stride 8").exit_code, 0);
  CliRun r = run("evaluate --model x=" + path("bad.pt") + " --data " + path("data") + " --json " + path("e.json"));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find(path("bad.pt")), std::string::npos) << r.output;
  write_file_atomic(
      path("cfg.yaml"),
      "predictor:\n  model_dim: 10\n  attention_heads: 4\n  neighbour_dropout: 1.0\ntraining:\n  epoch: 3\n");
  r = run("train --data " + path("data") + " --out " + path("m.pt") + " --config " + path("cfg.yaml"));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("predictor.attention_heads"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("training.epoch"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("predictor.neighbour_dropout"), std::string::npos) << r.output;
  r = run("train --data " + path("nodata") + " --out " + path("m.pt"));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("nodata"), std::string::npos) << r.output;
}

TEST_F(Cli, SigtermLeavesACheckpointAndResumeReachesTheUninterruptedModel) {
  ASSERT_EQ(run("synthetic-dataset --out " + path("data") + " --episodes 8 --stride 1 --duration 12").exit_code, 0);
  write_file_atomic(path("cfg.yaml"),
                    "predictor:\n  model_dim: 8  # [-]\n  feedforward_dim: 16\n  decoder_hidden: 16\n"
                    "training:\n  batch_size: 8\n  early_stopping_patience: 100\n");
  const std::string train = std::string(IAPLAN_BINARY) + " train --data " + path("data") + " --config " +
                            path("cfg.yaml") + " --seed 3 --epochs 8 --threads 1";
  ASSERT_EQ(run("train --data " + path("data") + " --config " + path("cfg.yaml") +
                " --seed 3 --epochs 8 --threads 1 --out " + path("full.pt"))
                .exit_code,
            0);
  // Send SIGTERM once the first epoch is reported; the training has 7 more to go.
  const std::string script = train + " --out " + path("part.pt") + " 2> " + path("log") + " & pid=$!; " +
                             "while ! grep -q 'epoch   1/8' " + path("log") + "; do sleep 0.02; done; " +
                             "kill -TERM $pid; wait $pid; echo $? > " + path("code");
  write_file_atomic(path("interrupt.sh"), script + "\n");
  ASSERT_EQ(std::system(("bash " + path("interrupt.sh")).c_str()), 0);
  EXPECT_EQ(std::stoi(read_file(path("code"))), 143);
  const std::string log = read_file(path("log"));
  EXPECT_NE(log.find("interrupted by SIGTERM"), std::string::npos) << log;
  EXPECT_NE(
      log.find("Resume with:\n  iaplan train --stage teacher --data " + path("data") + " --out " + path("part.pt")),
      std::string::npos)
      << log;
  EXPECT_NE(log.find("--seed 3 --epochs 8 --threads 1 --resume"), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(path("part.pt"))) << log;
  EXPECT_TRUE(fs::exists(path("part.ckpt"))) << log;
  CliRun r = run("train --data " + path("data") + " --config " + path("cfg.yaml") +
                 " --seed 3 --epochs 8 --threads 1 --out " + path("part.pt") + " --resume");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("resumed from its checkpoint after epoch"), std::string::npos) << r.output;
  EXPECT_TRUE(read_file(path("part.pt")) == read_file(path("full.pt")));
}

TEST_F(Cli, ComparePredictorsRunsEndToEndAndResumesOnlyWhatIsMissing) {
  ASSERT_EQ(run("synthetic-dataset --out " + path("hdv") + " --episodes 8 --stride 4").exit_code, 0);
  ASSERT_EQ(run("synthetic-dataset --kind av_hdv --out " + path("av") + " --episodes 12 --stride 4 --seed 5").exit_code,
            0);
  ASSERT_EQ(
      run("synthetic-dataset --kind av_hdv --out " + path("test") + " --episodes 4 --stride 4 --seed 9").exit_code, 0);
  write_file_atomic(
      path("cfg.yaml"),
      "predictor:\n  model_dim: 8  # [-]\n  feedforward_dim: 16\n  decoder_hidden: 16\n  head_hidden: 16\n"
      "training:\n  batch_size: 16\n");
  const std::string base = "compare-predictors --teacher-data " + path("hdv") + " --student-data " + path("av") +
                           " --test " + path("test") + " --student-sizes 3 --epochs 1 --config " + path("cfg.yaml") +
                           " --out " + path("out");
  CliRun r = run(base + " --seeds 2 --jobs 2 --label student=hint_kd");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("size 3 asks for 288 samples; the student set has 144: capped"), std::string::npos)
      << r.output;

  // Every row: the teacher, 2 seeds x 4 networks, cv and ca; all seven networks in the summary.
  const auto table = nlohmann::json::parse(read_file(path("out/table.json")));
  EXPECT_EQ(table["models"].size(), 1u + 2 * 4 + 2);
  ASSERT_EQ(table["summary"].size(), 7u);
  for (const auto& s : table["summary"]) {
    const std::string network = s["network"];
    const bool single = network == "teacher" || network == "cv" || network == "ca";
    EXPECT_EQ(s["models"], single ? 1 : 2) << network;
    for (const char* column : {"ade_m", "fde_m", "rmse_1s_m", "rmse_5s_m"}) {
      EXPECT_TRUE(s["scores"].contains(column)) << network << " " << column;
    }
  }
  EXPECT_EQ(table["sizes"][0]["capped"], true);
  EXPECT_EQ(table["sizes"][0]["samples"], 144);
  EXPECT_EQ(table["labels"]["student"], "hint_kd");
  EXPECT_EQ(table["reductions"].size(), 3u);
  const std::string md = read_file(path("out/table.md"));
  EXPECT_NE(md.find("| hint_kd | 2 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| ca | 1 |"), std::string::npos) << md;
  const auto manifest = nlohmann::json::parse(read_file(path("out/manifest.json")));
  EXPECT_EQ(manifest["state"], "complete");
  EXPECT_EQ(manifest["jobs"].size(), 9u);
  EXPECT_NE(manifest["jobs"][1]["command"].get<std::string>().find("iaplan train --stage student"), std::string::npos);

  // Delete one model (and its checkpoints): --resume trains only that one, now with one worker, and gets the
  // same bytes as the two-worker run; every other model file is left alone.
  const fs::path removed = path("out/models/student_size3_seed2.pt");
  const std::string removed_bytes = read_file(removed);
  std::map<std::string, fs::file_time_type> times;
  for (const auto& e : fs::directory_iterator(path("out/models"))) {
    const bool same_model = e.path().filename().string().rfind("student_size3_seed2.", 0) == 0;
    if (e.path().extension() == ".pt" && !same_model) times[e.path().string()] = fs::last_write_time(e);
  }
  for (const char* suffix : {".pt", ".ckpt", ".hint.pt", ".hint.ckpt"}) {
    fs::remove(path(std::string("out/models/student_size3_seed2") + suffix));
  }
  r = run(base + " --seeds 2 --jobs 1 --label student=hint_kd --resume");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("1 of 1 models finished, training 0"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("7 of 8 models finished, training 1 with 1 worker(s)"), std::string::npos) << r.output;
  EXPECT_TRUE(read_file(removed) == removed_bytes);
  for (const auto& [file, time] : times) EXPECT_EQ(fs::last_write_time(file), time) << file;
  EXPECT_EQ(nlohmann::json::parse(read_file(path("out/table.json"))), table);

  // A different run in the same folder is refused, naming the difference; so is a rerun without --resume.
  r = run(base + " --seeds 3 --resume");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("seeds: 2 vs 3"), std::string::npos) << r.output;
  r = run(base + " --seeds 2");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("add --resume"), std::string::npos) << r.output;
}
