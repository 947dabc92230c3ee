#include "checkpoint.hpp"

#include "iaplan/common/error.hpp"
#include "iaplan/common/files.hpp"
#include "iaplan/predict/training.hpp"

#include <ATen/CPUGeneratorImpl.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <mutex>
#include <sstream>

namespace iaplan::predict {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

constexpr const char* kCheckpointFormat = "iaplan-checkpoint";
constexpr std::int64_t kCheckpointVersion = 1;

torch::Tensor torch_rng_state() {
  auto generator = at::detail::getDefaultCPUGenerator();
  std::lock_guard<std::mutex> lock(generator.mutex());
  return generator.get_state();
}

void set_torch_rng_state(const torch::Tensor& state) {
  auto generator = at::detail::getDefaultCPUGenerator();
  std::lock_guard<std::mutex> lock(generator.mutex());
  generator.set_state(state);
}

json state_json(const PhaseState& s) {
  std::ostringstream rng;
  rng << s.rng;
  json j{{"epoch", s.epoch},
         {"stopped_early", s.stopped_early},
         {"learning_rate", s.learning_rate},
         {"best_epoch", s.best_epoch},
         {"best_ade_m", std::isfinite(s.best_ade_m) ? json(s.best_ade_m) : json()},
         {"best_fde_m", std::isfinite(s.best_fde_m) ? json(s.best_fde_m) : json()},
         {"epochs_without_improvement", s.epochs_without_improvement},
         {"first_train_loss", s.first_train_loss},
         {"last_train_loss", s.last_train_loss},
         {"rng", rng.str()}};
  j["best_criterion"] = s.best_criterion ? json(*s.best_criterion) : json();
  return j;
}

std::string first_line(const std::string& s) { return s.substr(0, s.find('\n')); }

}  // namespace

/// Writes the phase's checkpoint atomically.
void save_checkpoint(const fs::path& path, const std::string& run_key, const std::string& phase_label,
                     const std::string& init_checksum, InteractionPredictor& model, torch::optim::Optimizer& optimiser,
                     const PhaseState& s) {
  torch::serialize::OutputArchive archive;
  archive.write("iaplan_format", c10::IValue(std::string(kCheckpointFormat)));
  archive.write("format_version", c10::IValue(kCheckpointVersion));
  archive.write("run_key", c10::IValue(run_key));
  archive.write("phase", c10::IValue(phase_label));
  archive.write("init_checksum", c10::IValue(init_checksum));
  archive.write("state_json", c10::IValue(state_json(s).dump()));
  archive.write("order", torch::tensor(s.order, torch::kInt64));
  archive.write("torch_rng", torch_rng_state());
  torch::serialize::OutputArchive weights;
  model->save(weights);
  archive.write("model", weights);
  torch::serialize::OutputArchive best;
  for (std::size_t i = 0; i < s.best_state.size(); ++i) best.write("p" + std::to_string(i), s.best_state[i]);
  archive.write("best", best);
  torch::serialize::OutputArchive optimiser_archive;
  optimiser.save(optimiser_archive);
  archive.write("optimiser", optimiser_archive);
  std::ostringstream out;
  archive.save_to(out);
  write_file_atomic(path, out.str());
}

/// Restores a phase from its checkpoint. kStaleInit: the checkpoint started from other init weights (the
/// student's hint phase was continued since), so the phase must start afresh. Throws InputError naming the
/// file if it is not a checkpoint or belongs to a different run.
CheckpointLoad load_checkpoint(const fs::path& path, const std::string& run_key, const std::string& phase_label,
                               const std::string& init_checksum, InteractionPredictor& model,
                               torch::optim::Optimizer& optimiser, PhaseState& s) {
  const std::string name = path.string();
  const std::string bytes = read_file(path);
  torch::serialize::InputArchive archive;
  try {
    archive.load_from(bytes.data(), bytes.size());
  } catch (const c10::Error& e) {
    throw InputError("checkpoint '" + name +
                     "' is not readable (truncated or not a checkpoint): " + first_line(e.what_without_backtrace()));
  }
  c10::IValue value;
  if (!archive.try_read("iaplan_format", value) || !value.isString() || value.toStringRef() != kCheckpointFormat) {
    throw InputError("'" + name + "' is not an iaplan training checkpoint");
  }
  if (!archive.try_read("format_version", value) || !value.isInt() || value.toInt() != kCheckpointVersion) {
    throw InputError("checkpoint '" + name + "': unsupported format version (this build reads " +
                     std::to_string(kCheckpointVersion) + ")");
  }
  try {
    archive.read("run_key", value);
    const auto diff = run_key_differences(value.toStringRef(), run_key, /*ignore_epochs=*/true);
    if (!diff.empty()) {
      std::string msg = "checkpoint '" + name + "' belongs to a different training run (checkpoint vs now):";
      for (const auto& d : diff) msg += " " + d + ";";
      throw InputError(msg + " remove it or train without --resume");
    }
    archive.read("phase", value);
    if (value.toStringRef() != phase_label) {
      throw InputError("checkpoint '" + name + "' is of phase '" + value.toStringRef() + "', expected '" + phase_label +
                       "'");
    }
    archive.read("init_checksum", value);
    if (value.toStringRef() != init_checksum) return CheckpointLoad::kStaleInit;
    archive.read("state_json", value);
    const json j = json::parse(value.toStringRef());
    s.epoch = j.at("epoch").get<int>();
    s.stopped_early = j.at("stopped_early").get<bool>();
    s.learning_rate = j.at("learning_rate").get<double>();
    s.best_epoch = j.at("best_epoch").get<int>();
    s.best_ade_m =
        j.at("best_ade_m").is_null() ? std::numeric_limits<double>::infinity() : j.at("best_ade_m").get<double>();
    s.best_fde_m =
        j.at("best_fde_m").is_null() ? std::numeric_limits<double>::infinity() : j.at("best_fde_m").get<double>();
    s.epochs_without_improvement = j.at("epochs_without_improvement").get<int>();
    s.first_train_loss = j.at("first_train_loss").get<double>();
    s.last_train_loss = j.at("last_train_loss").get<double>();
    s.best_criterion.reset();
    if (!j.at("best_criterion").is_null()) s.best_criterion = j.at("best_criterion").get<double>();
    std::istringstream rng(j.at("rng").get<std::string>());
    rng >> s.rng;
    torch::Tensor order;
    archive.read("order", order);
    order = order.to(torch::kInt64).contiguous();
    if (order.numel() != static_cast<std::int64_t>(s.order.size())) {
      throw InputError("checkpoint '" + name + "': shuffle order of " + std::to_string(order.numel()) +
                       " samples, the training split has " + std::to_string(s.order.size()));
    }
    std::copy(order.data_ptr<std::int64_t>(), order.data_ptr<std::int64_t>() + order.numel(), s.order.begin());
    torch::Tensor rng_state;
    archive.read("torch_rng", rng_state);
    torch::serialize::InputArchive weights;
    archive.read("model", weights);
    model->load(weights);
    torch::serialize::InputArchive best;
    archive.read("best", best);
    for (std::size_t i = 0; i < s.best_state.size(); ++i) {
      torch::Tensor t;
      best.read("p" + std::to_string(i), t);
      s.best_state[i] = t.clone();
    }
    torch::serialize::InputArchive optimiser_archive;
    archive.read("optimiser", optimiser_archive);
    optimiser.load(optimiser_archive);
    set_torch_rng_state(rng_state);
  } catch (const c10::Error& e) {
    throw InputError("checkpoint '" + name + "' is damaged: " + first_line(e.what_without_backtrace()));
  } catch (const json::exception& e) {
    throw InputError("checkpoint '" + name + "' has a damaged state entry: " + e.what());
  }
  return CheckpointLoad::kRestored;
}

}  // namespace iaplan::predict
