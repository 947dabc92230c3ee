#include "iaplan/common/error.hpp"
#include "iaplan/config/reader.hpp"

#include <gtest/gtest.h>

#include <filesystem>

using iaplan::config::Document;
using iaplan::config::Range;

namespace {

struct Sample {
  double gap_m = 10.0;
  int steps = 20;
  bool enabled = true;
  std::string mode = "a";
  double lo = 1.0;
  double hi = 2.0;
};

void load(Document& doc, Sample& s) {
  auto root = doc.root();
  root.read("gap_m", s.gap_m, Range::positive());
  root.read("enabled", s.enabled);
  auto inner = root.section("inner");
  inner.read("steps", s.steps, Range::closed(1, 100));
  inner.read("mode", s.mode, {"a", "b"});
  inner.read_interval("range", s.lo, s.hi, Range::non_negative());
  doc.finish();
}

std::string error_of(const std::string& yaml) {
  auto doc = Document::from_string(yaml, "cfg.yaml");
  Sample s;
  try {
    load(doc, s);
  } catch (const iaplan::InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(ConfigReader, DefaultsSurviveEmptyDocument) {
  auto doc = Document::empty();
  Sample s;
  load(doc, s);
  EXPECT_DOUBLE_EQ(s.gap_m, 10.0);
  EXPECT_EQ(s.steps, 20);
}

TEST(ConfigReader, OverridesApply) {
  auto doc =
      Document::from_string("gap_m: 3.5\nenabled: false\ninner:\n  steps: 7\n  mode: b\n  range: [0, 4]\n", "cfg.yaml");
  Sample s;
  load(doc, s);
  EXPECT_DOUBLE_EQ(s.gap_m, 3.5);
  EXPECT_FALSE(s.enabled);
  EXPECT_EQ(s.steps, 7);
  EXPECT_EQ(s.mode, "b");
  EXPECT_DOUBLE_EQ(s.hi, 4.0);
}

TEST(ConfigReader, ReportsAllErrorsTogetherNamingFileKeyAndValue) {
  const std::string msg = error_of("gap_m: -1\nenabled: maybe\nbogus: 1\ninner:\n  steps: 2.5\n  mode: c\n");
  EXPECT_NE(msg.find("5 errors"), std::string::npos) << msg;
  EXPECT_NE(msg.find("cfg.yaml:1: key 'gap_m': value '-1'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("key 'enabled': value 'maybe': expected true or false"), std::string::npos) << msg;
  EXPECT_NE(msg.find("key 'bogus': unknown key"), std::string::npos) << msg;
  EXPECT_NE(msg.find("key 'inner.steps': value '2.5': expected an integer in [1, 100]"), std::string::npos) << msg;
  EXPECT_NE(msg.find("key 'inner.mode': value 'c': expected one of a, b"), std::string::npos) << msg;
}

TEST(ConfigReader, UnknownNestedKeyNamesFullPath) {
  const std::string msg = error_of("inner:\n  stepz: 3\n");
  EXPECT_NE(msg.find("key 'inner.stepz': unknown key"), std::string::npos) << msg;
}

TEST(ConfigReader, BadIntervalIsReported) {
  const std::string msg = error_of("inner:\n  range: [3, 1]\n");
  EXPECT_NE(msg.find("inner.range"), std::string::npos) << msg;
}

TEST(ConfigReader, SyntaxErrorNamesLine) {
  try {
    Document::from_string("a: [1, 2\nb: 3\n", "bad.yaml");
    FAIL();
  } catch (const iaplan::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.yaml:"), std::string::npos);
  }
}

TEST(ConfigReader, MissingFileIsNamed) {
  try {
    Document::from_file("/nonexistent/x.yaml");
    FAIL();
  } catch (const iaplan::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/x.yaml"), std::string::npos);
  }
}

TEST(ConfigReader, DirectoryIsNotAConfigFile) {
  try {
    Document::from_file(std::filesystem::temp_directory_path());
    FAIL();
  } catch (const iaplan::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("' is a directory"), std::string::npos) << e.what();
  }
}

TEST(ConfigReader, NonScalarKeysAreReportedNotThrown) {
  const std::string msg = error_of("? [a, b]\n: 1\ninner:\n  ? {x: 1}\n  : 2\n");
  EXPECT_NE(msg.find("2 errors"), std::string::npos) << msg;
  EXPECT_NE(msg.find("cfg.yaml:1: top level: a key that is a list (keys are names)"), std::string::npos) << msg;
  EXPECT_NE(msg.find("cfg.yaml:4: key 'inner': a key that is a mapping (keys are names)"), std::string::npos) << msg;
}

TEST(ConfigReader, NonFiniteAndWrongTypesAreNamed) {
  const std::string msg = error_of("gap_m: .nan\nenabled: [1]\ninner:\n  steps: .inf\n  mode: {a: 1}\n  range: 3\n");
  EXPECT_NE(msg.find("5 errors"), std::string::npos) << msg;
  EXPECT_NE(msg.find("cfg.yaml:1: key 'gap_m': value '.nan': expected a number > 0"), std::string::npos) << msg;
  EXPECT_NE(msg.find("cfg.yaml:2: key 'enabled': value 'a list': expected true or false"), std::string::npos) << msg;
  EXPECT_NE(msg.find("cfg.yaml:4: key 'inner.steps': value '.inf': expected an integer in [1, 100]"), std::string::npos)
      << msg;
  EXPECT_NE(msg.find("cfg.yaml:5: key 'inner.mode': value 'a mapping': expected a string"), std::string::npos) << msg;
  EXPECT_NE(msg.find("cfg.yaml:6: key 'inner.range': value '3': expected a list of numbers >= 0"), std::string::npos)
      << msg;
}
