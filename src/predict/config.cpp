#include "iaplan/predict/config.hpp"

#include "iaplan/common/error.hpp"
#include "iaplan/common/prediction.hpp"
#include "iaplan/common/json_read.hpp"

#include <nlohmann/json.hpp>

#include <sstream>

namespace iaplan::predict {

using config::Range;

bool PredictorConfig::operator==(const PredictorConfig& o) const { return differences(*this, o).empty(); }

void read_predictor_config(config::Section s, PredictorConfig& c) {
  s.read("model_dim", c.model_dim, Range::closed(4, 1024));
  s.read("attention_heads", c.attention_heads, Range::closed(1, 64));
  s.read("feedforward_dim", c.feedforward_dim, Range::closed(4, 4096));
  s.read("decoder_hidden", c.decoder_hidden, Range::closed(4, 4096));
  s.read("head_hidden", c.head_hidden, Range::closed(4, 4096));
  s.read("gate_hidden", c.gate_hidden, Range::closed(1, 4096));
  s.read("dropout", c.dropout, {0.0, 1.0, false, true});
  s.read("plan_input", c.plan_input);
  s.read("decoder_input", c.decoder_input, {"concat", "sum"});
  s.read("step_offset", c.step_offset, {"mean", "current_velocity"});
  s.read("neighbours", c.neighbours, Range::closed(0, kMaxNeighbours));
  s.read("neighbour_dropout", c.neighbour_dropout, {0.0, 1.0, false, true});
  if (c.attention_heads > 0 && c.model_dim % c.attention_heads != 0) {
    s.error("attention_heads", "a divisor of model_dim (" + std::to_string(c.model_dim) + ")");
  }
}

std::vector<std::string> student_init_names() { return {"random", "teacher_decoder", "teacher"}; }

void read_training_config(config::Section s, TrainingConfig& c) {
  s.read("epochs", c.epochs, Range::closed(1, 100000));
  s.read("batch_size", c.batch_size, Range::closed(1, 65536));
  s.read("learning_rate", c.learning_rate, Range::positive());
  s.read("lr_decay_per_epoch", c.lr_decay_per_epoch, {0.0, 1.0, true, false});
  s.read("weight_decay", c.weight_decay, Range::non_negative());
  s.read("grad_clip_norm", c.grad_clip_norm, Range::non_negative());
  s.read("early_stopping_patience", c.early_stopping_patience, Range::closed(1, 100000));
  s.read("validation_fraction", c.validation_fraction, {0.0, 1.0, true, true});
  s.read("student_validation_fraction", c.student_validation_fraction, {0.0, 1.0, true, true});
  s.read("distill_weight", c.distill_weight, Range::non_negative());
  s.read("distill_margin_m2", c.distill_margin_m2, Range::non_negative());
  s.read("whatif_weight", c.whatif_weight, Range::non_negative());
  s.read("whatif_accel_mps2", c.whatif_accel_mps2, Range::closed(0.0, 10.0));
  s.read("whatif_lateral_m", c.whatif_lateral_m, Range::closed(0.0, 20.0));
  s.read("student_init", c.student_init, student_init_names());
  s.read("gate_weight", c.gate_weight, Range::closed(0.0, 1000.0));
  s.read("branch_data", c.branch_data);
  for (const std::string& dir : c.branch_data) {
    if (dir.empty()) s.error("branch_data", "a list of non-empty directory paths");
  }
  s.read("branch_difference_weight", c.branch_difference_weight, Range::closed(0.0, 1000.0));
  s.read("branch_difference_scenes", c.branch_difference_scenes, Range::closed(1, 4096));
  if (c.branch_difference_weight > 0.0 && c.branch_data.empty()) {
    s.error("branch_difference_weight", "0 without training.branch_data (the loss needs counterfactual branches)");
  }
  s.read("threads", c.threads, Range::closed(1, 256));
}

namespace {
nlohmann::json as_json(const PredictorConfig& c) {
  return nlohmann::json{{"model_dim", c.model_dim},
                        {"attention_heads", c.attention_heads},
                        {"feedforward_dim", c.feedforward_dim},
                        {"decoder_hidden", c.decoder_hidden},
                        {"head_hidden", c.head_hidden},
                        {"gate_hidden", c.gate_hidden},
                        {"dropout", c.dropout},
                        {"plan_input", c.plan_input},
                        {"decoder_input", c.decoder_input},
                        {"step_offset", c.step_offset},
                        {"neighbours", c.neighbours},
                        {"neighbour_dropout", c.neighbour_dropout}};
}
}  // namespace

std::string to_json(const PredictorConfig& c) { return as_json(c).dump(); }

PredictorConfig predictor_config_from_json(const std::string& text, const std::string& source) {
  namespace jr = json_read;
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(source + ": malformed predictor architecture entry: " + e.what());
  }
  // The same ranges as the predictor: section of a config: a size field cannot ask for a huge network.
  const std::string where = source + ": architecture";
  PredictorConfig c;
  c.model_dim = static_cast<int>(jr::integer(j, "model_dim", where, 4, 1024));
  c.attention_heads = static_cast<int>(jr::integer(j, "attention_heads", where, 1, 64));
  c.feedforward_dim = static_cast<int>(jr::integer(j, "feedforward_dim", where, 4, 4096));
  c.decoder_hidden = static_cast<int>(jr::integer(j, "decoder_hidden", where, 4, 4096));
  c.head_hidden = static_cast<int>(jr::integer(j, "head_hidden", where, 4, 4096));
  c.gate_hidden = static_cast<int>(jr::integer(j, "gate_hidden", where, 1, 4096));
  c.dropout = jr::number(j, "dropout", where, 0.0, 0.999999);
  c.plan_input = jr::boolean(j, "plan_input", where);
  c.decoder_input = jr::string_or(j, "decoder_input", where, "sum");  // files before the option: Eq. (2) sum
  c.step_offset = jr::string_or(j, "step_offset", where, "mean");     // files before the option
  c.neighbours = j.contains("neighbours") ? static_cast<int>(jr::integer(j, "neighbours", where, 0, kMaxNeighbours))
                                          : 0;  // files before the scene encoder: pairwise
  c.neighbour_dropout = j.contains("neighbour_dropout") ? jr::number(j, "neighbour_dropout", where, 0.0, 0.999999)
                                                        : 0.0;  // files before the option
  if (c.model_dim % c.attention_heads != 0) {
    throw InputError(where + ": key 'attention_heads': " + std::to_string(c.attention_heads) +
                     " does not divide model_dim " + std::to_string(c.model_dim));
  }
  const auto expect_either = [&](const char* key, const std::string& value, const char* a, const char* b) {
    if (value != a && value != b) {
      throw InputError(where + ": key '" + key + "': expected \"" + a + "\" or \"" + b + "\", found \"" + value + "\"");
    }
  };
  expect_either("decoder_input", c.decoder_input, "concat", "sum");
  expect_either("step_offset", c.step_offset, "current_velocity", "mean");
  return c;
}

std::vector<std::string> differences(const PredictorConfig& a, const PredictorConfig& b) {
  const auto ja = as_json(a);
  const auto jb = as_json(b);
  std::vector<std::string> out;
  for (auto it = ja.begin(); it != ja.end(); ++it) {
    if (it.value() != jb.at(it.key())) {
      out.push_back(it.key() + ": " + it.value().dump() + " vs " + jb.at(it.key()).dump());
    }
  }
  return out;
}

}  // namespace iaplan::predict
