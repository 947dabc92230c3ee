#include "iaplan/config/reader.hpp"

#include "iaplan/common/error.hpp"
#include "iaplan/common/files.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>

namespace iaplan::config {

struct SectionState {
  YAML::Node node;  // a map, or undefined when the section is absent
  std::string prefix;
  std::string file;
  std::set<std::string> used;
  std::vector<std::string>* errors = nullptr;
  std::vector<std::shared_ptr<SectionState>>* all = nullptr;
  std::vector<std::string>* overrides = nullptr;
};

struct Document::State {
  std::string name;
  std::string text;
  std::vector<std::string> errors;
  std::vector<std::string> overrides;
  std::vector<std::shared_ptr<SectionState>> sections;
  std::shared_ptr<SectionState> root;
};

namespace {

std::string format_number(double v) {
  std::ostringstream out;
  out.precision(12);
  out << v;
  return out.str();
}

std::string describe_range(const Range& r) {
  const bool has_min = std::isfinite(r.min);
  const bool has_max = std::isfinite(r.max);
  if (has_min && has_max) {
    return std::string(r.min_open ? "in (" : "in [") + format_number(r.min) + ", " + format_number(r.max) +
           (r.max_open ? ")" : "]");
  }
  if (has_min) {
    return std::string(r.min_open ? "> " : ">= ") + format_number(r.min);
  }
  if (has_max) {
    return std::string(r.max_open ? "< " : "<= ") + format_number(r.max);
  }
  return "(finite)";
}

bool in_range(double v, const Range& r) {
  if (!std::isfinite(v)) {
    return false;
  }
  if (r.min_open ? !(v > r.min) : !(v >= r.min)) {
    return false;
  }
  if (r.max_open ? !(v < r.max) : !(v <= r.max)) {
    return false;
  }
  return true;
}

std::string scalar_text(const YAML::Node& n) {
  if (n.IsScalar()) {
    return n.Scalar();
  }
  if (n.IsSequence()) {
    return "a list";
  }
  if (n.IsMap()) {
    return "a mapping";
  }
  return "null";
}

std::string line_of(const YAML::Node& n) {
  const auto mark = n.Mark();
  if (mark.line < 0) {
    return "";
  }
  return ":" + std::to_string(mark.line + 1);
}

std::string value_text(double v) { return format_number(v); }
std::string value_text(int v) { return std::to_string(v); }
std::string value_text(unsigned long long v) { return std::to_string(v); }
std::string value_text(bool v) { return v ? "true" : "false"; }
std::string value_text(const std::string& v) { return "'" + v + "'"; }
template <typename T>
std::string value_text(const std::vector<T>& v) {
  std::string out = "[";
  for (std::size_t i = 0; i < v.size(); ++i) {
    out += (i > 0 ? ", " : "") + value_text(v[i]);
  }
  return out + "]";
}

}  // namespace

void Section::note_override(const std::string& key, const std::string& before, const std::string& after) {
  if (state_->overrides != nullptr && before != after) {
    state_->overrides->push_back(path(key) + ": " + before + " -> " + after);
  }
}

std::string Section::path(const std::string& key) const {
  return state_->prefix.empty() ? key : state_->prefix + "." + key;
}

bool Section::has(const std::string& key) const { return state_->node.IsMap() && state_->node[key].IsDefined(); }

void Section::error(const std::string& key, const std::string& expected) {
  std::string where = state_->file;
  if (state_->node.IsMap() && state_->node[key].IsDefined()) {
    where += line_of(state_->node[key]);
    state_->errors->push_back(where + ": key '" + path(key) + "': value '" + scalar_text(state_->node[key]) +
                              "': expected " + expected);
  } else {
    state_->errors->push_back(where + ": key '" + path(key) + "': expected " + expected);
  }
}

void Section::read(const std::string& key, double& value, Range range) {
  if (!has(key)) {
    return;
  }
  state_->used.insert(key);
  const YAML::Node n = state_->node[key];
  double v = 0.0;
  if (!n.IsScalar() || !YAML::convert<double>::decode(n, v)) {
    error(key, "a number " + describe_range(range));
    return;
  }
  if (!in_range(v, range)) {
    error(key, "a number " + describe_range(range));
    return;
  }
  note_override(key, value_text(value), value_text(v));
  value = v;
}

void Section::read(const std::string& key, int& value, Range range) {
  if (!has(key)) {
    return;
  }
  state_->used.insert(key);
  const YAML::Node n = state_->node[key];
  long long v = 0;
  if (!n.IsScalar() || !YAML::convert<long long>::decode(n, v)) {
    error(key, "an integer " + describe_range(range));
    return;
  }
  if (!in_range(static_cast<double>(v), range) || v > std::numeric_limits<int>::max() ||
      v < std::numeric_limits<int>::min()) {
    error(key, "an integer " + describe_range(range));
    return;
  }
  note_override(key, value_text(value), value_text(static_cast<int>(v)));
  value = static_cast<int>(v);
}

void Section::read(const std::string& key, unsigned long long& value) {
  if (!has(key)) {
    return;
  }
  state_->used.insert(key);
  const YAML::Node n = state_->node[key];
  unsigned long long v = 0;
  if (!n.IsScalar() || n.Scalar().find('-') != std::string::npos || !YAML::convert<unsigned long long>::decode(n, v)) {
    error(key, "a non-negative integer");
    return;
  }
  note_override(key, value_text(value), value_text(v));
  value = v;
}

void Section::read(const std::string& key, bool& value) {
  if (!has(key)) {
    return;
  }
  state_->used.insert(key);
  const YAML::Node n = state_->node[key];
  bool v = false;
  if (!n.IsScalar() || !YAML::convert<bool>::decode(n, v)) {
    error(key, "true or false");
    return;
  }
  note_override(key, value_text(value), value_text(v));
  value = v;
}

void Section::read(const std::string& key, std::string& value, const std::vector<std::string>& allowed) {
  if (!has(key)) {
    return;
  }
  state_->used.insert(key);
  const YAML::Node n = state_->node[key];
  if (!n.IsScalar()) {
    error(key, "a string");
    return;
  }
  const std::string& v = n.Scalar();
  if (!allowed.empty()) {
    bool found = false;
    std::string list;
    for (const auto& a : allowed) {
      found = found || a == v;
      list += (list.empty() ? "" : ", ") + a;
    }
    if (!found) {
      error(key, "one of " + list);
      return;
    }
  }
  note_override(key, value_text(value), value_text(v));
  value = v;
}

void Section::read(const std::string& key, std::vector<std::string>& value, const std::vector<std::string>& allowed) {
  if (!has(key)) {
    return;
  }
  state_->used.insert(key);
  const YAML::Node n = state_->node[key];
  std::string expected = "a list of strings";
  if (!allowed.empty()) {
    expected += " from {";
    for (std::size_t i = 0; i < allowed.size(); ++i) {
      expected += (i > 0 ? ", " : "") + allowed[i];
    }
    expected += "}";
  }
  if (!n.IsSequence()) {
    error(key, expected);
    return;
  }
  std::vector<std::string> out;
  for (std::size_t i = 0; i < n.size(); ++i) {
    if (!n[i].IsScalar() ||
        (!allowed.empty() && std::find(allowed.begin(), allowed.end(), n[i].Scalar()) == allowed.end())) {
      state_->errors->push_back(state_->file + line_of(n[i]) + ": key '" + path(key) + "[" + std::to_string(i) +
                                "]': value '" + scalar_text(n[i]) + "': expected " + expected);
      return;
    }
    out.push_back(n[i].Scalar());
  }
  note_override(key, value_text(value), value_text(out));
  value = std::move(out);
}

std::vector<std::string> Section::keys() const {
  std::vector<std::string> out;
  if (state_->node.IsMap()) {
    for (const auto& kv : state_->node) {
      out.push_back(kv.first.Scalar());
    }
  }
  return out;
}

void Section::read(const std::string& key, std::vector<double>& value, Range range) {
  if (!has(key)) {
    return;
  }
  state_->used.insert(key);
  const YAML::Node n = state_->node[key];
  if (!n.IsSequence()) {
    error(key, "a list of numbers " + describe_range(range));
    return;
  }
  std::vector<double> out;
  for (std::size_t i = 0; i < n.size(); ++i) {
    double v = 0.0;
    if (!n[i].IsScalar() || !YAML::convert<double>::decode(n[i], v) || !in_range(v, range)) {
      state_->errors->push_back(state_->file + line_of(n[i]) + ": key '" + path(key) + "[" + std::to_string(i) +
                                "]': value '" + scalar_text(n[i]) + "': expected a number " + describe_range(range));
      return;
    }
    out.push_back(v);
  }
  note_override(key, value_text(value), value_text(out));
  value = std::move(out);
}

void Section::read_interval(const std::string& key, double& min_value, double& max_value, Range range) {
  if (!has(key)) {
    return;
  }
  std::vector<double> pair{min_value, max_value};  // so that read() records a changed pair as an override
  const std::size_t errors_before = state_->errors->size();
  read(key, pair, range);
  if (state_->errors->size() != errors_before) {
    return;
  }
  if (pair.size() != 2 || pair[0] > pair[1]) {
    error(key, "a [min, max] pair with min <= max, each " + describe_range(range));
    return;
  }
  min_value = pair[0];
  max_value = pair[1];
}

Section Section::section(const std::string& key) {
  auto child = std::make_shared<SectionState>();
  child->prefix = path(key);
  child->file = state_->file;
  child->errors = state_->errors;
  child->all = state_->all;
  child->overrides = state_->overrides;
  if (has(key)) {
    state_->used.insert(key);
    const YAML::Node n = state_->node[key];
    if (n.IsMap()) {
      child->node = n;
    } else if (!n.IsNull()) {
      error(key, "a mapping of keys");
    }
  }
  state_->all->push_back(child);
  return Section(child);
}

Document::Document(std::unique_ptr<State> state) : state_(std::move(state)) {}
Document::Document(Document&&) noexcept = default;
Document& Document::operator=(Document&&) noexcept = default;
Document::~Document() = default;

Document Document::from_string(const std::string& text, const std::string& name) {
  auto state = std::make_unique<State>();
  state->name = name;
  state->text = text;
  state->root = std::make_shared<SectionState>();
  state->root->file = name;
  state->root->errors = &state->errors;
  state->root->all = &state->sections;
  state->root->overrides = &state->overrides;
  YAML::Node node;
  try {
    node = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError(name + ":" + std::to_string(e.mark.line + 1) + ": not valid YAML: " + e.msg);
  }
  if (node.IsMap()) {
    state->root->node = node;
  } else if (!node.IsNull() && node.IsDefined()) {
    throw InputError(name + ": expected a mapping of keys at the top level, found " + scalar_text(node));
  }
  state->sections.push_back(state->root);
  return Document(std::move(state));
}

Document Document::from_file(const std::filesystem::path& path) {
  if (!std::filesystem::exists(path)) {
    throw InputError("config file '" + path.string() + "' does not exist");
  }
  if (std::filesystem::is_directory(path)) {
    throw InputError("config file '" + path.string() + "' is a directory");
  }
  return from_string(read_file(path), path.string());
}

Document Document::empty() { return from_string("", "<defaults>"); }

Section Document::root() { return Section(state_->root); }
const std::string& Document::name() const { return state_->name; }
std::string Document::source_hash() const { return fnv1a_hex(state_->text); }

void Document::finish() {
  for (const auto& s : state_->sections) {
    if (!s->node.IsMap()) {
      continue;
    }
    for (const auto& kv : s->node) {
      if (!kv.first.IsScalar()) {  // "? [a, b]: 1" — YAML allows it, no config key is one
        state_->errors.push_back(s->file + line_of(kv.first) + ": " +
                                 (s->prefix.empty() ? std::string("top level") : "key '" + s->prefix + "'") +
                                 ": a key that is " + scalar_text(kv.first) + " (keys are names)");
        continue;
      }
      const std::string key = kv.first.Scalar();
      if (s->used.count(key) == 0) {
        state_->errors.push_back(s->file + line_of(kv.first) + ": key '" +
                                 (s->prefix.empty() ? key : s->prefix + "." + key) +
                                 "': unknown key (misspelt, or not valid in this section)");
      }
    }
  }
  if (!state_->errors.empty()) {
    std::string message = "invalid configuration (" + std::to_string(state_->errors.size()) + " error" +
                          (state_->errors.size() == 1 ? "" : "s") + "):";
    for (const auto& e : state_->errors) {
      message += "\n  " + e;
    }
    throw InputError(message);
  }
}

std::vector<std::string> Document::overrides() const { return state_->overrides; }

std::vector<std::string> Document::errors() const { return state_->errors; }

}  // namespace iaplan::config
