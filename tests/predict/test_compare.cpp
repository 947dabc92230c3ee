// compare-predictors' parts without training: sizes, subsamples by episode, spreads, reductions, what-if scores.
#include "iaplan/common/error.hpp"
#include "iaplan/predict/compare.hpp"
#include "iaplan/predict/metrics.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

using namespace iaplan;
using namespace iaplan::predict;

namespace {

Dataset episodes_of_sizes(const std::vector<int>& sizes) {
  SyntheticOptions o;
  o.episodes = static_cast<int>(sizes.size());
  o.duration_s = 12.0;
  o.window_stride = 1;
  Dataset full = make_synthetic_dataset(o);  // 36 windows per episode
  Dataset out;
  for (std::size_t e = 0; e < sizes.size(); ++e) {
    DatasetEpisode ep = full.episodes[e];
    const auto begin = full.records.begin() + ep.first_sample * layout::kRecordFloats;
    out.records.insert(out.records.end(), begin, begin + sizes[e] * layout::kRecordFloats);
    ep.samples = sizes[e];
    ep.first_sample = out.samples() - sizes[e];
    out.episodes.push_back(ep);
  }
  return out;
}

}  // namespace

TEST(Compare, StudentSizesAreFractionsOrAll) {
  EXPECT_EQ(parse_student_sizes("0.01,0.05, 0.2", "--student-sizes"),
            (std::vector<std::string>{"0.01", "0.05", "0.2"}));
  EXPECT_EQ(parse_student_sizes("all", "--student-sizes"), std::vector<std::string>{"all"});
  for (const char* bad : {"0.1,x", "0", "-0.5", "0.1,0.1", ""}) {
    try {
      parse_student_sizes(bad, "--student-sizes");
      ADD_FAILURE() << bad;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("--student-sizes"), std::string::npos) << e.what();
    }
  }
}

TEST(Compare, SubsamplesAreNestedWholeEpisodesAndCapped) {
  const Dataset student = episodes_of_sizes({10, 20, 30, 5, 15, 25});  // 105 samples
  StudentSize small{"0.1", 0.1, 30}, large{"0.5", 0.5, 70}, too_large{"2", 2.0, 400}, tiny{"x", 0.0, 1};
  const Dataset a = subsample_episodes(student, 7, small);
  const Dataset b = subsample_episodes(student, 7, large);
  const Dataset c = subsample_episodes(student, 7, too_large);
  const Dataset d = subsample_episodes(student, 7, tiny);
  EXPECT_GE(a.samples(), 30);
  EXPECT_GE(b.samples(), 70);
  EXPECT_EQ(a.samples(), small.samples);
  EXPECT_EQ(small.episodes, static_cast<int>(a.episodes.size()));
  EXPECT_FALSE(small.capped);
  // Nested: every episode of the smaller subsample is in the larger one.
  for (const auto& e : a.episodes) {
    EXPECT_TRUE(std::any_of(b.episodes.begin(), b.episodes.end(), [&](const auto& f) { return f.name == e.name; }));
  }
  // It stops at the episode that reaches the request: it overshoots by less than the largest episode (30).
  EXPECT_LT(a.samples(), 30 + 30);
  EXPECT_TRUE(too_large.capped);
  EXPECT_EQ(c.samples(), 105);
  EXPECT_EQ(d.episodes.size(), 2u);  // at least two episodes, so that the 90/10 split is possible
  // A fixed seed gives the same subsample; another seed another one.
  StudentSize again = small, other = small;
  EXPECT_EQ(dataset_checksum(subsample_episodes(student, 7, again)), dataset_checksum(a));
  bool differs = false;
  for (std::uint64_t seed = 8; seed < 12; ++seed) {
    differs |= dataset_checksum(subsample_episodes(student, seed, other)) != dataset_checksum(a);
  }
  EXPECT_TRUE(differs);
}

TEST(Compare, SpreadsAndReductionsOverSeeds) {
  CompareTable t;
  t.sizes = {{"0.1", 0.1, 10, 10, 2, false}};
  t.networks = {"teacher", "student", "hai", "cv"};
  t.columns = {"ade_m", "fde_m"};
  t.models = {{{"teacher", "", 1, "t.pt"}, {{"ade_m", 2.0}, {"fde_m", 4.0}}},
              {{"student", "0.1", 1, "s1.pt"}, {{"ade_m", 1.0}, {"fde_m", 2.0}}},
              {{"student", "0.1", 2, "s2.pt"}, {{"ade_m", 1.2}, {"fde_m", 2.4}}},
              {{"student", "0.1", 3, "s3.pt"}, {{"ade_m", 1.4}, {"fde_m", 1.6}}},
              {{"hai", "0.1", 1, "h.pt"}, {{"ade_m", 2.4}, {"fde_m", 3.0}}},
              {{"cv", "", 0, ""}, {{"ade_m", 3.0}}}};
  const Spread s = spread_of(t, "student", "0.1", "ade_m");
  EXPECT_EQ(s.count, 3);
  EXPECT_NEAR(s.mean, 1.2, 1e-12);
  EXPECT_NEAR(s.std, 0.2, 1e-12);  // sample std of 1.0, 1.2, 1.4
  EXPECT_DOUBLE_EQ(s.min, 1.0);
  EXPECT_DOUBLE_EQ(s.max, 1.4);
  EXPECT_EQ(spread_of(t, "teacher", "0.1", "ade_m").count, 1);  // size-independent
  EXPECT_EQ(spread_of(t, "cv", "0.1", "fde_m").count, 0);
  const auto json = nlohmann::json::parse(compare_table_json(t));
  ASSERT_EQ(json["reductions"].size(), 2u);  // vs teacher and vs hai; no ctf in this table
  EXPECT_EQ(json["reductions"][0]["student_vs"], "teacher");
  EXPECT_NEAR(json["reductions"][0]["ade_percent"].get<double>(), -40.0, 1e-9);  // 1.2 vs 2.0
  EXPECT_NEAR(json["reductions"][0]["fde_percent"].get<double>(), -50.0, 1e-9);  // 2.0 vs 4.0
  EXPECT_NEAR(json["reductions"][1]["ade_percent"].get<double>(), -50.0, 1e-9);  // 1.2 vs 2.4
  EXPECT_EQ(json["reductions"][0]["paper_simulator_ade_percent"], -34.97);
  const std::string md = compare_table_markdown(t);
  EXPECT_NE(md.find("| student | 3 | 1.200 ± 0.200 (1.000–1.400) | 2.000 ± 0.400 (1.600–2.400) |"), std::string::npos)
      << md;
  EXPECT_NE(md.find("| teacher | -40.0 % | -35.0 % | -50.0 % | -57.5 % |"), std::string::npos) << md;
  EXPECT_NE(md.find("| cv | 1 | 3.000 | – |"), std::string::npos) << md;
}

namespace {

/// One scene three times (the driven motion, then two candidates), with target futures at known offsets from
/// constant velocity: driven +10 m (must not count), candidates +1 m along s and +3 m along d.
Dataset branches_with_known_errors() {
  SyntheticOptions o;
  o.episodes = 1;
  o.duration_s = 12.0;
  const Dataset synthetic = make_synthetic_dataset(o);
  const PredictedPath cv = constant_velocity_prediction(scene_of(synthetic, 0));
  Dataset d;
  d.source = "test branches";
  const std::array<std::pair<double, double>, 3> offsets{{{10.0, 0.0}, {1.0, 0.0}, {0.0, 3.0}}};
  for (const auto& [ds, dd] : offsets) {
    d.records.insert(d.records.end(), synthetic.record(0), synthetic.record(0) + layout::kRecordFloats);
    float* target = d.records.data() + d.records.size() - layout::kRecordFloats + layout::kTargetFuture;
    for (int t = 0; t < kHorizonPoints; ++t) {
      target[2 * t] = static_cast<float>(cv[t].s_m + ds);
      target[2 * t + 1] = static_cast<float>(cv[t].d_m + dd);
    }
  }
  d.episodes.push_back({"scene000000", 0, 3, "av_hdv", {}});
  return d;
}

}  // namespace

TEST(Compare, CounterfactualScoresCountOnlyTheCandidateBranches) {
  const Dataset branches = branches_with_known_errors();
  const CounterfactualScorer scorer(branches);
  const auto cv = scorer.score({"cv", "", 0, {}});
  EXPECT_NEAR(cv.at("cf_ade_m"), 2.0, 1e-4);  // (1 + 3) / 2; the driven record's 10 m is not a candidate
  EXPECT_NEAR(cv.at("cf_fde_m"), 2.0, 1e-4);
  // Constant velocity answers every plan alike: it has no plan sensitivity, so no such columns.
  EXPECT_EQ(cv.count("cf_sensitivity_r"), 0u);
  EXPECT_EQ(cv.count("cf_sensitivity_slope"), 0u);
  // A data set without candidates (only driven records) is refused, naming it.
  Dataset driven_only = branches;
  driven_only.episodes = {{"scene000000", 0, 1, "av_hdv", {}}, {"scene000001", 1, 1, "av_hdv", {}}};
  try {
    CounterfactualScorer refused(driven_only);
    ADD_FAILURE() << "accepted a data set without candidate branches";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("test branches"), std::string::npos) << e.what();
  }
}
