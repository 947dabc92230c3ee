#include "iaplan/common/box.hpp"
#include "iaplan/common/road.hpp"
#include "iaplan/sim/frame.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace iaplan;
using namespace iaplan::sim;

TEST(Frame, AngleConventionKnownValues) {
  EXPECT_NEAR(heading_from_sumo_angle(90.0), 0.0, 1e-12);              // east
  EXPECT_NEAR(heading_from_sumo_angle(0.0), M_PI / 2, 1e-12);          // north
  EXPECT_NEAR(heading_from_sumo_angle(180.0), -M_PI / 2, 1e-12);       // south
  EXPECT_NEAR(std::abs(heading_from_sumo_angle(270.0)), M_PI, 1e-12);  // west
  EXPECT_NEAR(sumo_angle_from_heading(0.0), 90.0, 1e-12);
  EXPECT_NEAR(sumo_angle_from_heading(M_PI / 2), 0.0, 1e-12);
  EXPECT_NEAR(sumo_angle_from_heading(-M_PI / 2), 180.0, 1e-12);
}

TEST(Frame, PoseRoundTripAtManyHeadings) {
  for (int i = -36; i <= 36; ++i) {
    const PoseWorld p{12.5, -3.25, i * M_PI / 18.0 + 0.013};
    const PoseSumo s = to_sumo(p, 4.5);
    EXPECT_GE(s.angle_deg, 0.0);
    EXPECT_LT(s.angle_deg, 360.0);
    const PoseWorld back = from_sumo(s, 4.5);
    EXPECT_NEAR(back.x_m, p.x_m, 1e-9);
    EXPECT_NEAR(back.y_m, p.y_m, 1e-9);
    EXPECT_NEAR(std::remainder(back.heading_rad - p.heading_rad, 2 * M_PI), 0.0, 1e-9);
  }
}

TEST(Frame, FrontBumperIsHalfALengthAhead) {
  const PoseSumo s = to_sumo({0.0, 0.0, M_PI / 2}, 4.0);  // heading north
  EXPECT_NEAR(s.front_x_m, 0.0, 1e-12);
  EXPECT_NEAR(s.front_y_m, 2.0, 1e-12);
  EXPECT_NEAR(s.angle_deg, 0.0, 1e-12);
}

TEST(Frame, SentinelNeverLeavesTheAdapter) {
  EXPECT_FALSE(from_sumo_value(kSumoInvalid).has_value());
  EXPECT_FALSE(from_sumo_value(-1073741824.0 * 1.0).has_value());
  EXPECT_FALSE(from_sumo_value(std::nan("")).has_value());
  ASSERT_TRUE(from_sumo_value(-3.5).has_value());
  EXPECT_DOUBLE_EQ(*from_sumo_value(-3.5), -3.5);
}

TEST(ReferenceLine, FrenetRoundTripOnACurve) {
  std::vector<Point2> pts;
  for (int i = 0; i <= 90; ++i) {
    const double a = i * M_PI / 180.0;
    pts.push_back({100.0 * std::sin(a), 100.0 - 100.0 * std::cos(a)});
  }
  const ReferenceLine line(pts);
  EXPECT_NEAR(line.length_m(), 100.0 * M_PI / 2, 0.05);
  for (double s : {5.0, 40.0, 120.0}) {
    for (double d : {-2.0, 0.0, 3.5, 7.0}) {
      const Point2 w = line.to_world({s, d});
      const Frenet f = line.to_frenet(w);
      EXPECT_NEAR(f.s_m, s, 0.05);
      EXPECT_NEAR(f.d_m, d, 0.01);
    }
  }
  EXPECT_NEAR(line.curvature_1pm(80.0), 0.01, 1e-4);  // left turn, radius 100 m
}

TEST(Boxes, OverlapAndDistance) {
  const OrientedBox a{0, 0, 0, 4.5, 1.8};
  OrientedBox b{6.5, 0, 0, 4.5, 1.8};
  EXPECT_FALSE(boxes_overlap(a, b));
  EXPECT_NEAR(box_distance_m(a, b), 2.0, 1e-9);
  b.x_m = 4.0;
  EXPECT_TRUE(boxes_overlap(a, b));
  EXPECT_EQ(box_distance_m(a, b), 0.0);
  // Side by side in adjacent lanes: 3.5 m apart centre to centre, 1.7 m gap.
  const OrientedBox c{0, 3.5, 0, 4.5, 1.8};
  EXPECT_NEAR(box_distance_m(a, c), 1.7, 1e-9);
  // Rotated 45 degrees: a corner pokes into the other box.
  const OrientedBox d{3.2, 1.6, M_PI / 4, 4.5, 1.8};
  EXPECT_TRUE(boxes_overlap(a, d));
}
