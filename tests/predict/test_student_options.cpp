// The student options added after Algorithm 1 (issue 18): the student's initialisation from the teacher
// (training.student_init), the gate regularisation (training.gate_weight) and counterfactual branches as extra
// training data (training.branch_data): their config keys, where they apply, and that they do what they say.
#include "predict/model.hpp"

#include "iaplan/common/error.hpp"
#include "iaplan/common/files.hpp"
#include "iaplan/config/reader.hpp"
#include "iaplan/data/record.hpp"
#include "iaplan/predict/training.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace iaplan;
using namespace iaplan::predict;

namespace {

PredictorConfig small_config() {
  PredictorConfig c;
  c.model_dim = 16;
  c.attention_heads = 2;
  c.feedforward_dim = 32;
  c.decoder_hidden = 32;
  c.head_hidden = 32;
  c.gate_hidden = 8;
  c.dropout = 0.0;
  return c;
}

fs::path temp_path(const std::string& name) {
  return fs::temp_directory_path() / ("iaplan_test_student_options_" + std::to_string(::getpid()) + "_" + name);
}

Dataset tiny_data(int episodes, int stride, std::uint64_t seed = 1, const std::string& kind = "hdv_hdv") {
  SyntheticOptions opt;
  opt.episodes = episodes;
  opt.window_stride = stride;
  opt.duration_s = 12.0;
  opt.seed = seed;
  opt.kind = kind;
  return make_synthetic_dataset(opt);
}

/// A small teacher trained on `data` (3 epochs, seed 1).
fs::path train_teacher(const Dataset& data, const std::string& name) {
  const fs::path teacher = temp_path(name);
  TrainingRequest t;
  t.model = small_config();
  t.training.epochs = 3;
  t.seed = 1;
  train_model(data, t, teacher);
  return teacher;
}

TrainingRequest student_request(TrainingRecipe recipe, const fs::path& teacher, const std::string& init) {
  TrainingRequest req;
  req.recipe = recipe;
  req.model = small_config();
  req.teacher_model = teacher;
  req.training.epochs = 1;
  req.training.student_init = init;
  req.seed = 4;
  return req;
}

void remove_run(const fs::path& out) {
  for (const auto& p : {out, checkpoint_path(out), hint_model_path(out), checkpoint_path(hint_model_path(out))}) {
    fs::remove(p);
  }
}

/// The InputError message of train_model, empty if it did not throw.
std::string training_error(const Dataset& data, const TrainingRequest& req) {
  try {
    train_model(data, req, temp_path("never.pt"));
  } catch (const InputError& e) {
    return e.what();
  }
  return {};
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

/// The InputError message of reading `yaml`'s training: section, empty when it is accepted.
std::string training_config_error(const std::string& yaml, const std::string& name) {
  auto doc = config::Document::from_string(yaml, name);
  TrainingConfig c;
  read_training_config(doc.root().section("training"), c);
  try {
    doc.finish();
  } catch (const InputError& e) {
    return e.what();
  }
  return {};
}

/// Every parameter of `a` whose module is in `modules` equals `b`'s; `equal` false: every one differs.
void expect_modules(InteractionPredictor& a, InteractionPredictor& b, const std::vector<std::string>& modules,
                    bool equal) {
  auto pa = a->named_parameters(), pb = b->named_parameters();
  int checked = 0;
  for (const auto& p : pa) {
    const std::string module = p.key().substr(0, p.key().find('.'));
    if (std::find(modules.begin(), modules.end(), module) == modules.end()) continue;
    EXPECT_EQ(torch::equal(p.value(), pb[p.key()]), equal) << p.key();
    ++checked;
  }
  EXPECT_GT(checked, 0);
}

const std::vector<std::string> kEncoderModules = {"ego_encoder", "target_encoder", "road_encoder", "v2v1", "v2r1"};

}  // namespace

TEST(StudentOptions, ConfigReadsTheKeysAndNamesBadValues) {
  auto good = config::Document::from_string(
      "training:\n  student_init: teacher_decoder\n  gate_weight: 2.5\n  branch_data: [cf/a, /abs/b]\n", "good.yaml");
  TrainingConfig c;
  EXPECT_EQ(c.student_init, "random");  // Algorithm 1 is the default
  EXPECT_EQ(c.gate_weight, 0.0);
  EXPECT_TRUE(c.branch_data.empty());
  read_training_config(good.root().section("training"), c);
  good.finish();
  EXPECT_EQ(c.student_init, "teacher_decoder");
  EXPECT_EQ(c.gate_weight, 2.5);
  EXPECT_EQ(c.branch_data, (std::vector<std::string>{"cf/a", "/abs/b"}));

  const std::string msg =
      training_config_error("training:\n  student_init: teachr\n  gate_weight: -1\n  branch_data: cf/a\n", "bad.yaml");
  ASSERT_FALSE(msg.empty()) << "expected InputError";
  EXPECT_TRUE(contains(msg, "bad.yaml")) << msg;
  EXPECT_TRUE(contains(msg, "training.student_init")) << msg;
  EXPECT_TRUE(contains(msg, "teachr")) << msg;
  EXPECT_TRUE(contains(msg, "random, teacher_decoder, teacher")) << msg;
  EXPECT_TRUE(contains(msg, "training.gate_weight")) << msg;
  EXPECT_TRUE(contains(msg, "training.branch_data")) << msg;  // all three reported together
}

TEST(StudentInit, TeacherDecoderStartsTheStudentWithTheTeachersGateAndDecoder) {
  const Dataset data = tiny_data(4, 6);
  const fs::path teacher = train_teacher(data, "td_teacher.pt"), out = temp_path("td_student.pt");
  TrainingRequest req = student_request(TrainingRecipe::kStudent, teacher, "teacher_decoder");
  std::vector<PhaseStart> starts;
  req.on_phase_start = [&](const PhaseStart& p) { starts.push_back(p); };
  train_model(data, req, out);
  LoadedModel frozen = load_model_file(teacher);
  // Before training: the seeded random network with the teacher's gate and decoder copied into it.
  torch::manual_seed(4);
  InteractionPredictor expected(small_config());
  copy_parameters(frozen.model, expected, decoder_module_names());
  ASSERT_EQ(starts.size(), 2u);
  EXPECT_EQ(starts[0].parameters_fingerprint, parameters_fingerprint(expected));
  EXPECT_EQ(starts[0].init_model, teacher);
  // The hint stage trains the encoders only: its model still has the teacher's gate and decoder.
  LoadedModel hint = load_model_file(hint_model_path(out));
  expect_modules(hint.model, frozen.model, decoder_module_names(), true);
  expect_modules(hint.model, frozen.model, kEncoderModules, false);
  EXPECT_EQ(nlohmann::json::parse(hint.metadata.training_json)["student_init"], "teacher_decoder");
  EXPECT_EQ(nlohmann::json::parse(hint.metadata.training_json)["run_key"]["training"]["student_init"],
            "teacher_decoder");
  remove_run(out);
  remove_run(teacher);
}

TEST(StudentInit, TeacherStartsTheStudentAsTheTeacherAndRandomAsAlgorithm1) {
  const Dataset data = tiny_data(4, 6);
  const fs::path teacher = train_teacher(data, "ti_teacher.pt"), out = temp_path("ti_student.pt");
  std::vector<PhaseStart> starts;
  TrainingRequest req = student_request(TrainingRecipe::kDistill, teacher, "teacher");
  req.on_phase_start = [&](const PhaseStart& p) { starts.push_back(p); };
  train_model(data, req, out);
  LoadedModel frozen = load_model_file(teacher);
  ASSERT_EQ(starts.size(), 1u);
  EXPECT_EQ(starts[0].parameters_fingerprint, parameters_fingerprint(frozen.model));
  req.training.student_init = "random";
  train_model(data, req, out);
  torch::manual_seed(4);
  InteractionPredictor fresh(small_config());
  ASSERT_EQ(starts.size(), 2u);
  EXPECT_EQ(starts[1].parameters_fingerprint, parameters_fingerprint(fresh));
  EXPECT_TRUE(starts[1].init_model.empty());
  // The run key of a "random" run is the one written before the option existed.
  EXPECT_FALSE(nlohmann::json::parse(load_model_file(out).metadata.training_json)["run_key"]["training"].contains(
      "student_init"));
  remove_run(out);
  remove_run(teacher);
}

// The baselines start as the paper defines them whatever the config says, so one training config serves a
// whole comparison: their first phase's weights and run keys are those of student_init "random".
TEST(StudentInit, BaselinesIgnoreItAndStartAsThePaperDefines) {
  const Dataset data = tiny_data(4, 6);
  const fs::path teacher = train_teacher(data, "tb_teacher.pt"), out = temp_path("tb_model.pt");
  for (auto recipe :
       {TrainingRecipe::kHai, TrainingRecipe::kFinetune, TrainingRecipe::kTeacher, TrainingRecipe::kCtf}) {
    SCOPED_TRACE(to_string(recipe));
    const bool needs_teacher = recipe == TrainingRecipe::kFinetune || recipe == TrainingRecipe::kCtf;
    std::vector<std::string> fingerprints, keys;
    for (const std::string init : {"random", "teacher_decoder"}) {
      TrainingRequest req = student_request(recipe, needs_teacher ? teacher : fs::path(), init);
      req.on_phase_start = [&](const PhaseStart& p) { fingerprints.push_back(p.parameters_fingerprint); };
      EXPECT_EQ(training_error(data, req), "");
      keys.push_back(training_run_key(data, req));
    }
    ASSERT_EQ(fingerprints.size(), 2u);
    EXPECT_EQ(fingerprints[0], fingerprints[1]);
    EXPECT_EQ(keys[0], keys[1]);
  }
  remove_run(out);
  remove_run(temp_path("never.pt"));
  remove_run(teacher);
}

TEST(StudentInit, RefusedWhereItCannotApplyNamingTheKey) {
  const Dataset data = tiny_data(4, 6);
  const fs::path teacher = train_teacher(data, "tr_teacher.pt");
  TrainingRequest with_init = student_request(TrainingRecipe::kDistill, teacher, "teacher");
  with_init.init_model = teacher;
  EXPECT_TRUE(contains(training_error(data, with_init), "and --init both set the start weights"));
  // The decoder's sizes must match for teacher_decoder; an encoder size only matters for teacher.
  TrainingRequest other_decoder = student_request(TrainingRecipe::kDistill, teacher, "teacher_decoder");
  other_decoder.model.decoder_hidden = 16;
  const std::string msg = training_error(data, other_decoder);
  EXPECT_TRUE(contains(msg, "training.student_init 'teacher_decoder'")) << msg;
  EXPECT_TRUE(contains(msg, teacher.string())) << msg;
  EXPECT_TRUE(contains(msg, "decoder_hidden: 16 vs 32")) << msg;
  TrainingRequest other_encoder = student_request(TrainingRecipe::kDistill, teacher, "teacher_decoder");
  other_encoder.model.feedforward_dim = 16;
  EXPECT_EQ(training_error(data, other_encoder), "");
  other_encoder.training.student_init = "teacher";
  EXPECT_TRUE(contains(training_error(data, other_encoder), "feedforward_dim: 16 vs 32"));
  remove_run(temp_path("never.pt"));
  remove_run(teacher);
}

TEST(GateRegularisation, GateLossIsTheMeanSquaredGateDifference) {
  auto student = torch::tensor({0.1f, 0.5f, 1.0f}).view({3, 1}).requires_grad_(true);
  auto teacher = torch::tensor({0.9f, 0.5f, 0.4f}).view({3, 1}).requires_grad_(true);
  auto loss = gate_loss(student, teacher);
  EXPECT_NEAR(loss.item<double>(), (0.64 + 0.0 + 0.36) / 3.0, 1e-6);
  loss.backward();
  EXPECT_NEAR(student.grad()[0][0].item<double>(), 2.0 * (0.1 - 0.9) / 3.0, 1e-6);
  EXPECT_FALSE(teacher.grad().defined());  // the teacher's gate is a target
}

TEST(GateRegularisation, KeepsTheStudentsGateNearTheTeachers) {
  const Dataset data = tiny_data(6, 3);
  const fs::path teacher = train_teacher(data, "g_teacher.pt"), plain = temp_path("g_plain.pt"),
                 held = temp_path("g_held.pt");
  TrainingRequest req = student_request(TrainingRecipe::kCtf, teacher, "random");
  req.training.epochs = 10;
  req.training.learning_rate = 3e-3;
  req.training.batch_size = 16;
  req.training.early_stopping_patience = 1000;
  train_model(data, req, plain);
  req.training.gate_weight = 50.0;
  train_model(data, req, held);
  EXPECT_EQ(nlohmann::json::parse(load_model_file(held).metadata.training_json)["run_key"]["training"]["gate_weight"],
            50.0);
  torch::NoGradGuard no_grad;
  LoadedModel tm = load_model_file(teacher), pm = load_model_file(plain), hm = load_model_file(held);
  const Batch all = batch_from_records(records_tensor(data));
  const auto eps_teacher = tm.model->encode(all).eps;
  const double plain_gap = (pm.model->encode(all).eps - eps_teacher).abs().mean().item<double>();
  const double held_gap = (hm.model->encode(all).eps - eps_teacher).abs().mean().item<double>();
  EXPECT_LT(held_gap, 0.5 * plain_gap) << plain_gap << " -> " << held_gap;
  for (const auto& p : {plain, held}) remove_run(p);
  remove_run(teacher);
}

TEST(BranchData, JoinsTheTrainingSplitOfEveryPhaseButTheHintStage) {
  const Dataset data = tiny_data(4, 6);
  const Dataset extra = tiny_data(2, 6, 7, "av_hdv");
  const fs::path teacher = train_teacher(data, "b_teacher.pt"), out = temp_path("b_student.pt");
  const fs::path run = temp_path("cf_run");  // an `iaplan counterfactual --out` directory: run/branches/
  write_dataset(run / "branches", extra, "test");
  TrainingRequest req = student_request(TrainingRecipe::kStudent, teacher, "random");
  const TrainingReport without = train_model(data, req, out);
  req.training.branch_data = {run.string()};
  const TrainingReport with = train_model(data, req, out);
  EXPECT_EQ(with.train_samples, without.train_samples + extra.samples());
  const auto provenance = nlohmann::json::parse(load_model_file(out).metadata.training_json);
  EXPECT_EQ(provenance["branch_samples"], extra.samples());
  EXPECT_EQ(provenance["run_key"]["branch_data"][0]["checksum"], dataset_checksum(extra));
  EXPECT_EQ(nlohmann::json::parse(load_model_file(hint_model_path(out)).metadata.training_json)["branch_samples"], 0);
  // The key holds the contents: other branches are another run; a data set directory is read as it is.
  const std::string key = training_run_key(data, req);
  write_dataset(run / "branches", tiny_data(2, 6, 8, "av_hdv"), "test");
  const std::string other_key = training_run_key(data, req);
  const auto diff = run_key_differences(key, other_key, false);
  ASSERT_EQ(diff.size(), 1u);
  EXPECT_EQ(diff[0].rfind("branch_data: ", 0), 0u) << diff[0];
  req.training.branch_data = {(run / "branches").string()};
  EXPECT_TRUE(run_key_differences(training_run_key(data, req), other_key, false).empty());
  req.training.branch_data = {(run / "missing").string()};
  const std::string msg = training_error(data, req);
  EXPECT_TRUE(contains(msg, "training.branch_data '" + (run / "missing").string() + "'")) << msg;
  remove_run(out);
  fs::remove_all(run);
  remove_run(teacher);
}

TEST(BranchData, TheModelLearnsTheBranchResponses) {
  // Branches from another world (the synthetic AV–HDV response, a softer target): with them in the training
  // split the distilled student predicts them better than without.
  const Dataset data = tiny_data(6, 3);
  const Dataset branches = tiny_data(4, 3, 5, "av_hdv");
  const fs::path teacher = train_teacher(data, "l_teacher.pt"), plain = temp_path("l_plain.pt"),
                 with = temp_path("l_with.pt"), dir = temp_path("l_branches");
  write_dataset(dir, branches, "test");
  TrainingRequest req = student_request(TrainingRecipe::kCtf, teacher, "teacher");
  req.training.epochs = 20;
  req.training.learning_rate = 3e-3;
  req.training.batch_size = 16;
  req.training.early_stopping_patience = 1000;
  train_model(data, req, plain);
  req.training.branch_data = {dir.string()};
  train_model(data, req, with);
  torch::NoGradGuard no_grad;
  LoadedModel pm = load_model_file(plain), wm = load_model_file(with);
  pm.model->eval();
  wm.model->eval();
  const Batch b = batch_from_records(records_tensor(branches));
  const double plain_ade = (pm.model->forward(b) - b.target_future).norm(2, 2).mean().item<double>();
  const double with_ade = (wm.model->forward(b) - b.target_future).norm(2, 2).mean().item<double>();
  EXPECT_LT(with_ade, 0.9 * plain_ade) << plain_ade << " -> " << with_ade;
  for (const auto& p : {plain, with}) remove_run(p);
  fs::remove_all(dir);
  remove_run(teacher);
}

TEST(BranchData, ResumingReachesTheUninterruptedWeights) {
  const Dataset data = tiny_data(5, 4);
  const fs::path teacher = train_teacher(data, "rb_teacher.pt"), dir = temp_path("rb_branches");
  write_dataset(dir, tiny_data(2, 4, 9, "av_hdv"), "test");
  const fs::path full = temp_path("rb_full.pt"), part = temp_path("rb_part.pt");
  TrainingRequest req = student_request(TrainingRecipe::kCtf, teacher, "teacher_decoder");
  req.training.branch_data = {dir.string()};
  req.training.gate_weight = 1.0;
  req.training.branch_difference_weight = 1.0;  // its scene draws come from the checkpointed generator
  req.training.epochs = 3;
  req.training.early_stopping_patience = 100;
  train_model(data, req, full);
  req.training.epochs = 1;
  train_model(data, req, part);
  req.training.epochs = 3;
  req.resume = true;
  train_model(data, req, part);
  EXPECT_TRUE(read_file(part) == read_file(full));
  for (const auto& p : {full, part}) remove_run(p);
  fs::remove_all(dir);
  remove_run(teacher);
}

namespace {

/// Counterfactual-like branch scenes from the records of `base`: each record becomes one scene of five
/// branches with the same history whose AV plan changes speed by dv ∈ {−2, −1, 0, 1, 2} m/s (held over the
/// horizon) and whose target answers with `gain` · dv of it. One episode per scene, as `iaplan counterfactual`
/// writes them.
Dataset plan_response_branches(const Dataset& base, double gain) {
  Dataset out;
  out.source = "branches";
  for (std::int64_t r = 0; r < base.samples(); ++r) {
    out.episodes.push_back({"scene" + std::to_string(r), out.samples(), 5, "av_hdv", {}});
    for (int k = -2; k <= 2; ++k) {
      std::vector<float> rec(base.record(r), base.record(r) + data::layout::kRecordFloats);
      for (int t = 0; t < kHorizonPoints; ++t) {
        const float shift = static_cast<float>(k) * 0.2F * static_cast<float>(t + 1);  // dv·t, dt 0.2 s
        rec[data::layout::kEgoFuture + 2 * t] += shift;
        rec[data::layout::kTargetFuture + 2 * t] += static_cast<float>(gain) * shift;
      }
      out.records.insert(out.records.end(), rec.begin(), rec.end());
    }
  }
  return out;
}

/// Mean absolute error of the model's scene-centred responses (what scene_centred_loss compares) on `branches`.
double centred_error(InteractionPredictor& model, const Dataset& branches) {
  torch::NoGradGuard no_grad;
  model->eval();
  const Batch b = batch_from_records(records_tensor(branches));
  const auto groups = torch::arange(branches.samples(), torch::kInt64).div(5, "floor");
  const auto scenes = static_cast<std::int64_t>(branches.episodes.size());
  auto centred = [&](const torch::Tensor& x) {
    auto sums = torch::zeros({scenes, x.size(1), x.size(2)}).index_add(0, groups, x);
    return x - (sums / 5.0).index_select(0, groups);
  };
  return (centred(model->forward(b)) - centred(b.target_future)).abs().mean().item<double>();
}

}  // namespace

TEST(BranchDifference, SceneCentredLossOnlySeesTheDifferencesBetweenOneScenesPlans) {
  // Two scenes of two and three plans; the prediction is the truth plus a per-scene offset: no loss.
  const auto truth = torch::randn({5, 25, 2});
  const auto group = torch::tensor({0, 0, 1, 1, 1}, torch::kInt64);
  const auto offset = torch::tensor({3.0F, 3.0F, -7.0F, -7.0F, -7.0F}).view({5, 1, 1});
  EXPECT_NEAR(scene_centred_loss(truth + offset, truth, group, 2).item<double>(), 0.0, 1e-6);
  // One plan of the second scene moved by 0.3 m in s at every step: centred, that plan is off by 0.2 m and
  // the scene's two others by −0.1 m, all below β = 1 m: SmoothL1 = 0.5 · mean of the squares over 5·25·2.
  auto moved = truth.clone();
  moved.select(0, 4).select(1, 0).add_(0.3);
  const double expected = 0.5 * 25.0 * (0.2 * 0.2 + 2 * 0.1 * 0.1) / (5.0 * 25.0 * 2.0);
  auto pred = (moved + offset).requires_grad_(true);
  const auto loss = scene_centred_loss(pred, truth, group, 2);
  EXPECT_NEAR(loss.item<double>(), expected, 1e-6);
  loss.backward();
  EXPECT_NEAR(pred.grad().select(0, 0).abs().sum().item<double>(), 0.0, 1e-7);  // the first scene is exact
  EXPECT_GT(pred.grad().select(0, 4).abs().sum().item<double>(), 0.0);
}

TEST(BranchDifference, ConfigNamesTheKeysAndNeedsBranchData) {
  auto good = config::Document::from_string(
      "training:\n  branch_data: [cf/a]\n  branch_difference_weight: 2.0\n  branch_difference_scenes: 6\n",
      "good.yaml");
  TrainingConfig c;
  EXPECT_EQ(c.branch_difference_weight, 0.0);  // off by default
  read_training_config(good.root().section("training"), c);
  good.finish();
  EXPECT_EQ(c.branch_difference_weight, 2.0);
  EXPECT_EQ(c.branch_difference_scenes, 6);

  const std::string msg =
      training_config_error("training:\n  branch_difference_weight: 1.5\n  branch_difference_scenes: 0\n", "bad.yaml");
  ASSERT_FALSE(msg.empty()) << "expected InputError";
  EXPECT_TRUE(contains(msg, "bad.yaml")) << msg;
  EXPECT_TRUE(contains(msg, "training.branch_difference_scenes")) << msg;
  EXPECT_TRUE(contains(msg, "training.branch_difference_weight': value '1.5'")) << msg;
  EXPECT_TRUE(contains(msg, "without training.branch_data")) << msg;  // both reported together
}

TEST(BranchDifference, TeachesHowMuchThePlanMovesTheTarget) {
  // A world where the target answers 0.8 of the plan's speed change: the training data and the branch data
  // are scenes of that world. With the branches only as records the teacher fits the answer among all the
  // windows' other variation; the difference loss isolates it, so the teacher's scene-centred error on
  // held-out scenes is lower, and its run key records the setting.
  const Dataset data = plan_response_branches(tiny_data(8, 3, 10, "av_hdv"), 0.8);
  const Dataset train_branches = plan_response_branches(tiny_data(3, 6, 11, "av_hdv"), 0.8);
  const Dataset test_branches = plan_response_branches(tiny_data(2, 6, 12, "av_hdv"), 0.8);
  const fs::path dir = temp_path("d_branches"), plain = temp_path("d_plain.pt"), with = temp_path("d_with.pt");
  write_dataset(dir, train_branches, "test");
  TrainingRequest req;
  req.model = small_config();
  req.seed = 1;
  req.training.epochs = 12;
  req.training.learning_rate = 1e-3;
  req.training.batch_size = 16;
  req.training.early_stopping_patience = 1000;
  req.training.branch_data = {dir.string()};
  train_model(data, req, plain);
  req.training.branch_difference_weight = 4.0;
  train_model(data, req, with);
  LoadedModel pm = load_model_file(plain), wm = load_model_file(with);
  const auto key = nlohmann::json::parse(wm.metadata.training_json)["run_key"]["training"];
  EXPECT_EQ(key["branch_difference_weight"], 4.0);
  EXPECT_EQ(key["branch_difference_scenes"], 8);
  EXPECT_FALSE(nlohmann::json::parse(pm.metadata.training_json)["run_key"]["training"].contains(
      "branch_difference_weight"));  // off: the run keys of earlier models stay valid
  const double plain_error = centred_error(pm.model, test_branches);
  const double with_error = centred_error(wm.model, test_branches);
  EXPECT_LT(with_error, 0.7 * plain_error) << plain_error << " -> " << with_error;
  // Without scenes of two or more branches the loss has nothing to compare: refused, naming the key.
  Dataset singles;
  for (std::int64_t r = 0; r < train_branches.samples(); r += 5) {
    singles.episodes.push_back({"scene" + std::to_string(r), singles.samples(), 1, "av_hdv", {}});
    singles.records.insert(singles.records.end(), train_branches.record(r),
                           train_branches.record(r) + data::layout::kRecordFloats);
  }
  write_dataset(dir, singles, "test");
  EXPECT_TRUE(contains(training_error(data, req), "training.branch_difference_weight")) << training_error(data, req);
  for (const auto& p : {plain, with}) remove_run(p);
  fs::remove_all(dir);
}
