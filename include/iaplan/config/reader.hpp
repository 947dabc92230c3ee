#pragma once
// Reading YAML configs into plain structs with defaults (STYLE.md "Configuration is data with defaults,
// validated once"). A stage's loader reads each field it knows from a Section; every unknown key, wrong type
// and out-of-range value is collected, and Document::finish() throws one InputError listing all of them,
// each naming the file, the key, the value and what was expected. yaml-cpp stays out of this header.

#include <filesystem>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace iaplan::config {

/// Closed interval a number must lie in (open at an end when the matching flag is set).
struct Range {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_open = false;
  bool max_open = false;

  static Range at_least(double v) { return {v, std::numeric_limits<double>::infinity(), false, false}; }
  static Range positive() { return {0.0, std::numeric_limits<double>::infinity(), true, false}; }
  static Range non_negative() { return at_least(0.0); }
  static Range closed(double lo, double hi) { return {lo, hi, false, false}; }
  static Range unit() { return closed(0.0, 1.0); }
};

class Document;
struct SectionState;

/// A YAML mapping inside a Document. Missing keys leave the destination at its default.
class Section {
 public:
  void read(const std::string& key, double& value, Range range = {});
  void read(const std::string& key, int& value, Range range = {});
  void read(const std::string& key, unsigned long long& value);
  void read(const std::string& key, bool& value);
  /// `allowed` empty: any string.
  void read(const std::string& key, std::string& value, const std::vector<std::string>& allowed = {});
  void read(const std::string& key, std::vector<double>& value, Range range = {});
  /// A list of strings, each from `allowed` unless it is empty.
  void read(const std::string& key, std::vector<std::string>& value, const std::vector<std::string>& allowed = {});
  /// A [min, max] pair of numbers inside `range` with min <= max.
  void read_interval(const std::string& key, double& min_value, double& max_value, Range range = {});

  /// A nested mapping; a missing key gives an empty section (all defaults).
  Section section(const std::string& key);
  bool has(const std::string& key) const;
  /// The keys of this mapping in file order (for sections whose keys are names, e.g. `predictors:`).
  std::vector<std::string> keys() const;

  /// Records a validation error for `key` (for checks that involve several fields).
  void error(const std::string& key, const std::string& expected);
  /// Dotted path of `key` in this section, e.g. "planner.lane_change_time_s".
  std::string path(const std::string& key) const;

 private:
  void note_override(const std::string& key, const std::string& before, const std::string& after);
  friend class Document;
  explicit Section(std::shared_ptr<SectionState> state) : state_(std::move(state)) {}
  std::shared_ptr<SectionState> state_;
};

/// A parsed YAML file (or string). Holds the error list shared by all its sections.
class Document {
 public:
  /// Throws InputError if the file is missing, unreadable or not valid YAML (with the line).
  static Document from_file(const std::filesystem::path& path);
  /// `name` stands for the file in messages.
  static Document from_string(const std::string& text, const std::string& name);
  /// No file: every struct keeps its defaults.
  static Document empty();

  Section root();
  const std::string& name() const;
  /// Content hash of the source text (for manifests).
  std::string source_hash() const;

  /// Reports keys never read by any section as unknown, then throws InputError listing every error if
  /// there is any.
  void finish();
  std::vector<std::string> errors() const;
  /// Every key whose value in the file differs from the value its destination held when it was read (the
  /// code's default, for a fresh struct), as "section.key: default -> file value", in reading order. Lets a
  /// test check that a shipped file restates the code's defaults (one source of the defaults).
  std::vector<std::string> overrides() const;

  Document(Document&&) noexcept;
  Document& operator=(Document&&) noexcept;
  ~Document();

 private:
  struct State;
  explicit Document(std::unique_ptr<State> state);
  std::unique_ptr<State> state_;
};

}  // namespace iaplan::config
