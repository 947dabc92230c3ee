#include "iaplan/predict/config.hpp"

#include "iaplan/common/error.hpp"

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
  if (c.attention_heads > 0 && c.model_dim % c.attention_heads != 0) {
    s.error("attention_heads", "a divisor of model_dim (" + std::to_string(c.model_dim) + ")");
  }
}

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
                        {"step_offset", c.step_offset}};
}
}  // namespace

std::string to_json(const PredictorConfig& c) { return as_json(c).dump(); }

PredictorConfig predictor_config_from_json(const std::string& text, const std::string& source) {
  PredictorConfig c;
  try {
    const auto j = nlohmann::json::parse(text);
    c.model_dim = j.at("model_dim").get<int>();
    c.attention_heads = j.at("attention_heads").get<int>();
    c.feedforward_dim = j.at("feedforward_dim").get<int>();
    c.decoder_hidden = j.at("decoder_hidden").get<int>();
    c.head_hidden = j.at("head_hidden").get<int>();
    c.gate_hidden = j.at("gate_hidden").get<int>();
    c.dropout = j.at("dropout").get<double>();
    c.plan_input = j.at("plan_input").get<bool>();
    c.decoder_input = j.value("decoder_input", std::string("sum"));  // files before the option: Eq. (2) sum
    c.step_offset = j.value("step_offset", std::string("mean"));     // files before the option
  } catch (const nlohmann::json::exception& e) {
    throw InputError(source + ": malformed predictor architecture entry: " + e.what());
  }
  if (c.model_dim <= 0 || c.attention_heads <= 0 || c.model_dim % c.attention_heads != 0 || c.feedforward_dim <= 0 ||
      c.decoder_hidden <= 0 || c.head_hidden <= 0 || c.gate_hidden <= 0 ||
      (c.decoder_input != "sum" && c.decoder_input != "concat") ||
      (c.step_offset != "mean" && c.step_offset != "current_velocity")) {
    throw InputError(source + ": invalid predictor architecture " + text);
  }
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
