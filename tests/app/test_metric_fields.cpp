// The per-episode metrics as experiment tables and manifests see them (src/experiment/metric_fields.cpp).
#include "iaplan/experiment/metric_fields.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <string>

using namespace iaplan;

TEST(MetricFields, HardBrakingIsARateThatRoundTripsAndOldManifestsDeriveIt) {
  sim::EpisodeMetrics m;
  m.max_imposed_decel_mps2 = 4.2;
  m.imposed_hard_braking = true;
  const nlohmann::json j = experiment::metrics_json(m);
  ASSERT_TRUE(j.contains("imposed_hard_braking"));
  EXPECT_TRUE(j["imposed_hard_braking"].get<bool>());
  EXPECT_TRUE(experiment::metrics_from_json(j).imposed_hard_braking);
  bool listed = false;
  for (const experiment::MetricField& f : experiment::metric_fields()) {
    if (std::string(f.name) == "imposed_hard_braking") {
      listed = true;
      EXPECT_EQ(f.kind, experiment::MetricField::Kind::kRate);
      EXPECT_TRUE(f.in_summary);
    }
  }
  EXPECT_TRUE(listed);
  // A manifest written before the rate has only the deceleration: the rate follows from the 3 m/s² threshold.
  for (const auto& [decel, hard] :
       {std::pair{2.99, false}, std::pair{sim::kHardBraking_mps2, true}, std::pair{0.0, false}}) {
    nlohmann::json old = experiment::metrics_json(m);
    old.erase("imposed_hard_braking");
    old["max_imposed_decel_mps2"] = decel;
    EXPECT_EQ(experiment::metrics_from_json(old).imposed_hard_braking, hard) << decel;
  }
}
