// Model files: round trip, and a named InputError for every kind of bad file.
#include "predict/model.hpp"

#include "app/cli_helpers.hpp"
#include "predict/model_archive.hpp"

#include "iaplan/common/error.hpp"
#include "iaplan/common/files.hpp"
#include "iaplan/predict/transformer_predictor.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <limits>
#include <map>
#include <sstream>

namespace fs = std::filesystem;
using namespace iaplan;
using namespace iaplan::predict;

namespace {

PredictorConfig tiny_config() {
  PredictorConfig c;
  c.model_dim = 8;
  c.attention_heads = 2;
  c.feedforward_dim = 16;
  c.decoder_hidden = 16;
  c.head_hidden = 8;
  c.gate_hidden = 4;
  c.dropout = 0.0;
  return c;
}

fs::path temp_file(const std::string& name) {
  return fs::temp_directory_path() / ("iaplan_test_model_" + std::to_string(::getpid()) + "_" + name);
}

std::string load_error(const fs::path& path, const PredictorConfig* expected = nullptr) {
  try {
    TransformerPredictor::load(path, expected);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(ModelFile, SaveLoadGivesIdenticalPredictions) {
  SyntheticOptions opt;
  opt.episodes = 1;
  const Dataset data = make_synthetic_dataset(opt);
  auto original = TransformerPredictor::create_untrained(tiny_config(), 21);
  const fs::path path = temp_file("roundtrip.pt");
  original->save(path);
  EXPECT_FALSE(fs::exists(path.string() + ".tmp." + std::to_string(::getpid())));
  auto loaded = TransformerPredictor::load(path);
  EXPECT_EQ(loaded->config(), tiny_config());
  const auto a = original->predict(scene_of(data, 2), {ego_future_of(data, 2), ego_future_of(data, 5)});
  const auto b = loaded->predict(scene_of(data, 2), {ego_future_of(data, 2), ego_future_of(data, 5)});
  ASSERT_TRUE(a.ok() && b.ok());
  for (int i = 0; i < 2; ++i) {
    for (int k = 0; k < kHorizonPoints; ++k) {
      EXPECT_EQ(a.hdv[i][k].s_m, b.hdv[i][k].s_m);
      EXPECT_EQ(a.hdv[i][k].d_m, b.hdv[i][k].d_m);
    }
  }
  fs::remove(path);
}

TEST(ModelFile, NormalisationAndCovarianceAreStored) {
  torch::manual_seed(3);
  InteractionPredictor model(tiny_config());
  model->set_normalisation(torch::tensor({1.0f, 2.0f}), torch::tensor({30.0f, 3.0f}), torch::tensor({20.0f, 0.0f}),
                           torch::tensor({5.0f, 0.5f}), torch::tensor({4.0f, 0.0f}), torch::tensor({1.0f, 0.1f}));
  ModelMetadata meta;
  meta.config = tiny_config();
  meta.step_covariance.assign(kHorizonPoints, Covariance2{0.5, 0.1, 0.2});
  const fs::path path = temp_file("norm.pt");
  save_model_file(path, model, meta);
  const LoadedModel loaded = load_model_file(path);
  const auto buffers = loaded.model->named_buffers();
  EXPECT_FLOAT_EQ(buffers["pos_scale"][0].item<float>(), 30.0f);
  EXPECT_FLOAT_EQ(buffers["delta_offset"][0].item<float>(), 4.0f);
  ASSERT_EQ(loaded.metadata.step_covariance.size(), static_cast<std::size_t>(kHorizonPoints));
  EXPECT_DOUBLE_EQ(loaded.metadata.step_covariance[7].sd, 0.1);
  fs::remove(path);
}

TEST(ModelFile, BadFilesGiveNamedErrors) {
  auto predictor = TransformerPredictor::create_untrained(tiny_config(), 22);
  const fs::path good = temp_file("good.pt");
  predictor->save(good);
  const std::string bytes = read_file(good);

  const fs::path missing = temp_file("missing.pt");
  std::string msg = load_error(missing);
  EXPECT_NE(msg.find(missing.string()), std::string::npos) << msg;

  const fs::path truncated = temp_file("truncated.pt");
  write_file_atomic(truncated, bytes.substr(0, bytes.size() / 2));
  msg = load_error(truncated);
  EXPECT_NE(msg.find(truncated.string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("not a readable model archive"), std::string::npos) << msg;

  const fs::path text = temp_file("text.pt");
  write_file_atomic(text, "time_s,vehicle_id\n0,1\n");
  msg = load_error(text);
  EXPECT_NE(msg.find(text.string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("not a readable model archive"), std::string::npos) << msg;

  const fs::path foreign = temp_file("foreign.pt");
  {
    torch::serialize::OutputArchive archive;
    archive.write("weights", torch::ones({3}));
    archive.save_to(foreign.string());
  }
  msg = load_error(foreign);
  EXPECT_NE(msg.find(foreign.string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("not an iaplan predictor model"), std::string::npos) << msg;

  PredictorConfig other = tiny_config();
  other.model_dim = 12;
  other.plan_input = false;
  msg = load_error(good, &other);
  EXPECT_NE(msg.find(good.string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("model_dim: 8 vs 12"), std::string::npos) << msg;
  EXPECT_NE(msg.find("plan_input: true vs false"), std::string::npos) << msg;
  const PredictorConfig same = tiny_config();
  EXPECT_EQ(load_error(good, &same), "");

  // Weights of one configuration under the architecture entry of another.
  const fs::path mixed = temp_file("mixed.pt");
  {
    torch::manual_seed(1);
    InteractionPredictor model(tiny_config());
    torch::serialize::OutputArchive archive, weights;
    archive.write("iaplan_format", c10::IValue(std::string("iaplan-predictor")));
    archive.write("format_version", c10::IValue(static_cast<std::int64_t>(1)));
    PredictorConfig wider = tiny_config();
    wider.decoder_hidden = 32;
    archive.write("config_json", c10::IValue(to_json(wider)));
    model->save(weights);
    archive.write("model", weights);
    archive.save_to(mixed.string());
  }
  msg = load_error(mixed);
  EXPECT_NE(msg.find(mixed.string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("parameter 'h0_projection.weight' has shape"), std::string::npos) << msg;
  for (const auto& p : {good, truncated, text, foreign, mixed}) fs::remove(p);
}

TEST(ModelFile, ContainerCheckCatchesDamageLibtorchWouldLoad) {
  const unsigned char check[] = "123456789";
  EXPECT_EQ(crc32(check, 9), 0xCBF43926U);  // the standard CRC-32 check value
  auto predictor = TransformerPredictor::create_untrained(tiny_config(), 23);
  const fs::path good = temp_file("container.pt");
  predictor->save(good);
  const std::string bytes = read_file(good);
  fs::remove(good);
  EXPECT_NO_THROW(check_model_container(bytes, "good.pt"));
  const auto error = [](const std::string& b) -> std::string {
    try {
      load_model_bytes(b, "models/m.pt");
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  };
  // One flipped bit in the first non-empty tensor: libtorch alone loads it (no CRC checks in its reader).
  const auto le16 = [&](std::size_t at) {
    return static_cast<std::size_t>(static_cast<unsigned char>(bytes[at])) |
           static_cast<std::size_t>(static_cast<unsigned char>(bytes[at + 1])) << 8;
  };
  std::string entry;
  std::size_t data = 0;
  for (int k = 0; k < 10 && entry.empty(); ++k) {
    const std::string candidate = "archive/data/" + std::to_string(k);
    ASSERT_NE(bytes.find(candidate), std::string::npos);
    const std::size_t local = bytes.find(candidate) - 30;  // the local header precedes the name
    data = local + 30 + le16(local + 26) + le16(local + 28);
    if (bytes.compare(data, 4, "PK\x03\x04") != 0) entry = candidate;  // an empty entry ends where the next begins
  }
  ASSERT_FALSE(entry.empty());
  std::string flipped = bytes;
  flipped[data] = static_cast<char>(flipped[data] ^ 0x01);
  std::string msg = error(flipped);
  EXPECT_NE(msg.find("model file 'models/m.pt' is damaged: entry '" + entry + "' fails its CRC-32 check"),
            std::string::npos)
      << msg;
  // The metadata pickle edited in place (model_dim 8 -> 9): caught before the architecture is read.
  std::string edited = bytes;
  const std::size_t dim = edited.find("\"model_dim\":8");
  ASSERT_NE(dim, std::string::npos);
  edited[dim + 12] = '9';
  msg = error(edited);
  EXPECT_NE(msg.find("is damaged: entry 'archive/data.pkl' fails its CRC-32 check"), std::string::npos) << msg;
  // A flipped byte inside a deflated TorchScript code entry: caught after inflating it.
  {
    const auto u16 = [&](std::size_t at) { return le16(at); };
    const auto u32 = [&](std::size_t at) { return le16(at) | le16(at + 2) << 16; };
    const std::size_t eocd = bytes.size() - 22;
    std::size_t pos = u32(eocd + 16);
    std::string code;
    for (std::size_t i = 0; i < u16(eocd + 10) && code.empty(); ++i) {
      if (u16(pos + 10) == 8 && u32(pos + 20) > 16) {  // deflated, some bytes of data
        const std::size_t local = u32(pos + 42);
        const std::size_t start = local + 30 + u16(local + 26) + u16(local + 28);
        code = bytes.substr(pos + 46, u16(pos + 28));
        std::string damaged = bytes;
        damaged[start + u32(pos + 20) / 2] = static_cast<char>(damaged[start + u32(pos + 20) / 2] ^ 0x10);
        msg = error(damaged);
      }
      pos += 46 + u16(pos + 28) + u16(pos + 30) + u16(pos + 32);
    }
    ASSERT_FALSE(code.empty()) << "no deflated entry in the model file";
    EXPECT_NE(msg.find("model file 'models/m.pt' is damaged: entry '" + code + "'"), std::string::npos) << msg;
  }
  // Cut anywhere: no end record.
  for (const std::size_t keep : {std::size_t{0}, std::size_t{21}, bytes.size() / 3, bytes.size() - 1}) {
    msg = error(bytes.substr(0, keep));
    EXPECT_NE(msg.find("model file 'models/m.pt' is not a readable model archive"), std::string::npos) << keep << msg;
  }
  // Garbage appended after the end record.
  msg = error(bytes + "trailing");
  EXPECT_NE(msg.find("no zip end-of-central-directory record"), std::string::npos) << msg;
}

// libtorch 1.13's unpickler resizes a string to the length a pickle opcode declares before reading it: a
// file with valid CRCs and a 4 GB string length made it touch 4 GB (found by tests/fuzz/fuzz_model_file).
TEST(ModelFile, PickleLengthsMustFitTheirEntry) {
  auto predictor = TransformerPredictor::create_untrained(tiny_config(), 24);
  const fs::path good = temp_file("pickle.pt");
  predictor->save(good);
  std::string bytes = read_file(good);
  fs::remove(good);
  const auto le = [&](std::size_t at, int width) {
    std::uint64_t v = 0;
    for (int i = width - 1; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(bytes[at + i]);
    return static_cast<std::size_t>(v);
  };
  // BINUNICODE 'X', u32 length 16, "iaplan-predictor": declare 0xffffff00 bytes instead.
  const std::size_t text = bytes.find(std::string("X\x10\0\0\0iaplan-predictor", 21));
  ASSERT_NE(text, std::string::npos);
  bytes.replace(text + 1, 4, std::string("\0\xff\xff\xff", 4));
  // Restamp data.pkl's CRC-32 in the central directory, as a crafted file would.
  const std::size_t eocd = bytes.size() - 22;
  std::size_t pos = le(eocd + 16, 4);
  for (std::size_t i = 0; i < le(eocd + 10, 2); ++i) {
    const std::size_t name_length = le(pos + 28, 2);
    if (bytes.compare(pos + 46, name_length, "archive/data.pkl") == 0) {
      const std::size_t local = le(pos + 42, 4);
      const std::size_t data = local + 30 + le(local + 26, 2) + le(local + 28, 2);
      const std::uint32_t crc = crc32(reinterpret_cast<const unsigned char*>(bytes.data()) + data, le(pos + 20, 4));
      for (int k = 0; k < 4; ++k) bytes[pos + 16 + k] = static_cast<char>(crc >> (8 * k));
    }
    pos += 46 + name_length + le(pos + 30, 2) + le(pos + 32, 2);
  }
  try {
    check_model_container(bytes, "crafted.pt");
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("model file 'crafted.pt' is damaged: entry 'archive/data.pkl': pickle data "
                                         "declares 4294967040 bytes"),
              std::string::npos)
        << e.what();
  }
}

TEST(ModelFile, ArchitectureEntryIsRangeCheckedBeforeBuildingTheNetwork) {
  const auto error = [](const std::string& json) -> std::string {
    try {
      predictor_config_from_json(json, "model file 'm.pt'");
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  };
  const std::string good = to_json(tiny_config());
  EXPECT_EQ(predictor_config_from_json(good, "m"), tiny_config());
  const auto with = [&](const std::string& key, const std::string& value) {
    auto j = nlohmann::json::parse(good);
    j[key] = nlohmann::json::parse(value);
    return j.dump();
  };
  EXPECT_NE(error(with("model_dim", "100000000"))
                .find("model file 'm.pt': architecture: key 'model_dim': expected an integer in [4, 1024], found "
                      "100000000"),
            std::string::npos);
  EXPECT_NE(error(with("model_dim", "8.5")).find("key 'model_dim': expected an integer in [4, 1024], found 8.5"),
            std::string::npos);
  EXPECT_NE(error(with("attention_heads", "3")).find("key 'attention_heads': 3 does not divide model_dim 8"),
            std::string::npos);
  EXPECT_NE(error(with("dropout", "1")).find("key 'dropout': expected a number in [0, 0.999999], found 1"),
            std::string::npos);
  EXPECT_NE(error(with("plan_input", "1")).find("key 'plan_input': expected true or false, found 1"),
            std::string::npos);
  EXPECT_NE(error(with("decoder_input", "\"mul\"")).find("key 'decoder_input': expected \"concat\" or \"sum\""),
            std::string::npos);
  EXPECT_NE(error("[1, 2]").find("architecture: expected a JSON object, found [1,2]"), std::string::npos);
}

TEST(ModelFile, NonFiniteWeightsGiveNonFiniteStatus) {
  torch::manual_seed(4);
  InteractionPredictor model(tiny_config());
  {
    torch::NoGradGuard no_grad;
    model->head->parameters().back().fill_(std::numeric_limits<float>::quiet_NaN());
  }
  ModelMetadata meta;
  meta.config = tiny_config();
  const fs::path path = temp_file("nan.pt");
  save_model_file(path, model, meta);
  auto predictor = TransformerPredictor::load(path);
  SyntheticOptions opt;
  opt.episodes = 1;
  const Dataset data = make_synthetic_dataset(opt);
  const auto r = predictor->predict(scene_of(data, 0), {ego_future_of(data, 0)});
  EXPECT_EQ(r.status, PredictionStatus::kNonFinite);
  EXPECT_TRUE(r.hdv.empty());
  fs::remove(path);
}

TEST(ModelFile, ArchitectureJsonRoundTripsAndOldFilesKeepTheirMeaning) {
  PredictorConfig c;
  c.step_offset = "current_velocity";
  EXPECT_EQ(predictor_config_from_json(to_json(c), "test"), c);
  c.neighbours = 8;
  c.neighbour_dropout = 0.25;
  EXPECT_EQ(predictor_config_from_json(to_json(c), "test"), c);
  // Written before decoder_input and step_offset existed: Eq. (2) as printed, steps from the data's mean.
  const PredictorConfig old = predictor_config_from_json(
      R"({"model_dim":32,"attention_heads":2,"feedforward_dim":64,"decoder_hidden":64,"head_hidden":64,)"
      R"("gate_hidden":32,"dropout":0.1,"plan_input":true})",
      "old");
  EXPECT_EQ(old.decoder_input, "sum");
  EXPECT_EQ(old.step_offset, "mean");
  EXPECT_EQ(old.neighbours, 0);
  EXPECT_EQ(old.neighbour_dropout, 0.0);
  EXPECT_THROW(predictor_config_from_json(R"({"model_dim":32,"attention_heads":2,"feedforward_dim":64,)"
                                          R"("decoder_hidden":64,"head_hidden":64,"gate_hidden":32,"dropout":0.1,)"
                                          R"("plan_input":true,"step_offset":"velocity"})",
                                          "bad"),
               InputError);
}

// The same files through the binary: `evaluate --model`, `train --init` and `train --teacher` exit 2 naming
// the file and what is wrong with it, and leave the output they were asked to write untouched.
TEST(ModelFileCli, EveryBadModelFileExitsTwoNamingIt) {
  test::ScratchDir dir;
  SyntheticOptions opt;
  opt.episodes = 4;
  opt.duration_s = 12.0;
  opt.window_stride = 6;
  write_dataset(dir.path() / "ds", make_synthetic_dataset(opt), "test");
  const fs::path good = dir.path() / "good.pt";
  TransformerPredictor::create_untrained(tiny_config(), 5)->save(good);
  const std::string bytes = read_file(good);

  std::map<std::string, std::string> files;  // file name → expected message after "model file 'PATH'"
  const auto add = [&](const std::string& name, const std::string& contents, const std::string& message) {
    write_file_atomic(dir.path() / name, contents);
    files[name] = message;
  };
  std::string corrupt = bytes;
  const std::size_t pickle = bytes.find("\"model_dim\":8");  // inside the stored metadata pickle
  ASSERT_NE(pickle, std::string::npos);
  corrupt[pickle + 1] = 'M';
  add("corrupt.pt", corrupt, " is damaged: entry 'archive/data.pkl' fails its CRC-32 check");
  add("truncated.pt", bytes.substr(0, bytes.size() * 2 / 3),
      " is not a readable model archive (truncated or not a model file): no zip end-of-central-directory record");
  add("config.pt", "predictor:\n  model_dim: 8\n", " is not a readable model archive (truncated or not a model file)");
  add("samples.pt", read_file(dir.path() / "ds/samples.f32"), " is not a readable model archive");
  {
    torch::serialize::OutputArchive archive;
    archive.write("weights", torch::ones({3}));
    std::ostringstream out;
    archive.save_to(out);
    add("foreign.pt", out.str(), " is a torch archive but not an iaplan predictor model");
  }
  const auto archive_with = [](const std::string& config_json) {
    torch::manual_seed(1);
    InteractionPredictor model(tiny_config());
    torch::serialize::OutputArchive archive, weights;
    archive.write("iaplan_format", c10::IValue(std::string("iaplan-predictor")));
    archive.write("format_version", c10::IValue(static_cast<std::int64_t>(1)));
    archive.write("config_json", c10::IValue(config_json));
    model->save(weights);
    archive.write("model", weights);
    std::ostringstream out;
    archive.save_to(out);
    return out.str();
  };
  PredictorConfig wider = tiny_config();
  wider.decoder_hidden = 32;
  add("other_architecture.pt", archive_with(to_json(wider)),
      ": parameter 'h0_projection.weight' has shape [16, 48], the architecture needs [32, 48]");
  PredictorConfig huge = tiny_config();
  huge.model_dim = 1000000;
  add("huge.pt", archive_with(to_json(huge)),
      ": architecture: key 'model_dim': expected an integer in [4, 1024], found 1000000");

  const std::string existing = (dir.path() / "existing.json").string();
  write_file_atomic(existing, "keep me");
  const auto expect_exit_2 = [&](const std::string& args, const std::string& message) {
    const test::CommandResult r = test::run_iaplan(args);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.output;
    EXPECT_NE(r.output.find(message), std::string::npos) << "expected: " << message << "\n" << r.output;
    EXPECT_EQ(read_file(existing), "keep me") << args;
  };
  const std::string data = " --data " + (dir.path() / "ds").string();
  for (const auto& [name, message] : files) {
    const std::string path = (dir.path() / name).string();
    expect_exit_2("evaluate --model m=" + path + data + " --json " + existing, "model file '" + path + "'" + message);
  }
  const std::string corrupt_path = (dir.path() / "corrupt.pt").string();
  expect_exit_2("train --init " + corrupt_path + data + " --out " + existing + " --epochs 1",
                "model file '" + corrupt_path + "'" + files["corrupt.pt"]);
  const std::string huge_path = (dir.path() / "huge.pt").string();
  expect_exit_2("train --stage hint --teacher " + huge_path + data + " --out " + existing + " --epochs 1",
                "model file '" + huge_path + "'" + files["huge.pt"]);
  // A sound student of another width than its teacher.
  PredictorConfig twelve = tiny_config();
  twelve.model_dim = 12;
  const fs::path student = dir.path() / "student12.pt";
  TransformerPredictor::create_untrained(twelve, 6)->save(student);
  expect_exit_2(
      "train --stage hint --teacher " + good.string() + " --init " + student.string() + data + " --out " + existing +
          " --epochs 1",
      "hint stage: the student's h0 (model_dim 12) must match the teacher's (model_dim 8 in '" + good.string() + "')");
}
