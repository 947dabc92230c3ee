// Calibrated error regions: split-conformal radius, bias handling, the paper's single ellipse, coverage and
// the calibration file.
#include "iaplan/common/error.hpp"
#include "iaplan/uq/calibration.hpp"
#include "iaplan/uq/ellipse.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace iaplan::uq {
namespace {

// Errors whose step k has standard deviations (σ_s, σ_d) growing with k, correlated by rho, with a mean.
std::vector<TrajectoryError> gaussian_errors(int n, unsigned seed, RoadPoint2 mean = {}, double rho = 0.3) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> z(0.0, 1.0);
  std::vector<TrajectoryError> out(static_cast<std::size_t>(n));
  for (auto& e : out) {
    for (int k = 0; k < kHorizonPoints; ++k) {
      const double ss = 0.2 + 0.1 * k;
      const double sd = 0.05 + 0.01 * k;
      const double a = z(rng);
      const double b = z(rng);
      e[k] = {mean.s_m + ss * a, mean.d_m + sd * (rho * a + std::sqrt(1.0 - rho * rho) * b)};
    }
  }
  return out;
}

// Light tails: errors uniform in a rectangle growing with the horizon. The Gaussian χ² ellipse of their
// covariance contains almost the whole rectangle (over-covers); the conformal radius does not.
std::vector<TrajectoryError> uniform_errors(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<TrajectoryError> out(static_cast<std::size_t>(n));
  for (auto& e : out) {
    for (int k = 0; k < kHorizonPoints; ++k) {
      e[k] = {(0.2 + 0.1 * k) * u(rng), (0.05 + 0.01 * k) * u(rng)};
    }
  }
  return out;
}

TEST(Calibration, ConformalRadiusOfGaussianErrorsIsTheChiSquareRadius) {
  CalibrationOptions options;
  const auto steps = fit_step_uncertainty(gaussian_errors(4000, 1), gaussian_errors(4000, 2), options);
  ASSERT_EQ(steps.size(), static_cast<std::size_t>(kHorizonPoints));
  for (int k : {0, 12, 24}) {
    EXPECT_NEAR(steps[k].radius, std::sqrt(chi_square_2dof(0.95)), 0.08) << k;
    EXPECT_NEAR(std::sqrt(steps[k].covariance.ss), 0.2 + 0.1 * k, 0.05 * (0.2 + 0.1 * k)) << k;
  }
  const CoverageReport held_out = coverage(gaussian_errors(4000, 3), steps);
  for (int k = 0; k < kHorizonPoints; ++k) {
    EXPECT_NEAR(held_out.inside_fraction[k], 0.95, 0.015) << k;
  }
  EXPECT_LT(held_out.whole_trajectory, held_out.inside_fraction[0]);
  EXPECT_GT(held_out.area_m2[24], held_out.area_m2[0]);
}

TEST(Calibration, ConformalCoversNonGaussianErrorsWhereTheGaussianRadiusDoesNot) {
  CalibrationOptions conformal;
  CalibrationOptions gaussian;
  gaussian.method = CalibrationMethod::kGaussianPerStep;
  const auto fit = uniform_errors(3000, 4);
  const auto quantile = uniform_errors(3000, 5);
  const auto test = uniform_errors(4000, 6);
  const CoverageReport c = coverage(test, fit_step_uncertainty(fit, quantile, conformal));
  const CoverageReport g = coverage(test, fit_step_uncertainty(fit, {}, gaussian));
  for (int k : {0, 24}) {
    EXPECT_NEAR(c.inside_fraction[k], 0.95, 0.015) << k;
    EXPECT_GT(g.inside_fraction[k], 0.99) << k;  // the χ² radius misses the stated level
    EXPECT_GT(g.area_m2[k], 1.2 * c.area_m2[k]) << k;
  }
}

TEST(Calibration, BiasIsEitherTheCentreShiftOrPartOfTheRadius) {
  const RoadPoint2 mean{3.0, -0.5};
  const auto fit = gaussian_errors(3000, 7, mean);
  const auto quantile = gaussian_errors(3000, 8, mean);
  CalibrationOptions shift;
  CalibrationOptions widen;
  widen.bias = BiasHandling::kInRadius;
  const auto shifted = fit_step_uncertainty(fit, quantile, shift);
  const auto widened = fit_step_uncertainty(fit, quantile, widen);
  EXPECT_NEAR(shifted[10].bias.s_m, 3.0, 0.1);
  EXPECT_NEAR(shifted[10].bias.d_m, -0.5, 0.02);
  EXPECT_EQ(widened[10].bias.s_m, 0.0);
  const auto test = gaussian_errors(4000, 9, mean);
  const CoverageReport a = coverage(test, shifted);
  const CoverageReport b = coverage(test, widened);
  for (int k : {0, 10, 24}) {
    EXPECT_NEAR(a.inside_fraction[k], 0.95, 0.015) << k;
    EXPECT_NEAR(b.inside_fraction[k], 0.95, 0.015) << k;
    EXPECT_GT(b.area_m2[k], a.area_m2[k]) << k;  // carrying the bias in the radius costs area
  }
}

TEST(Calibration, PaperSingleEllipseIsOneRegionForAllSteps) {
  CalibrationOptions paper;
  paper.method = CalibrationMethod::kPaperSingle;
  const auto steps = fit_step_uncertainty(gaussian_errors(2000, 10), {}, paper);
  for (int k = 1; k < kHorizonPoints; ++k) {
    EXPECT_EQ(steps[k].covariance.ss, steps[0].covariance.ss);
    EXPECT_EQ(steps[k].radius, std::sqrt(chi_square_2dof(0.95)));
  }
  // Errors growing with the horizon: one ellipse over-covers early steps and under-covers late ones.
  const CoverageReport c = coverage(gaussian_errors(2000, 11), steps);
  EXPECT_GT(c.inside_fraction[0], 0.99);
  EXPECT_LT(c.inside_fraction[24], 0.9);
}

TEST(Calibration, FiniteSampleQuantileRank) {
  // 19 quantile errors: ⌈20 · 0.95⌉ = 19, the largest score, so all 19 lie inside.
  const auto fit = gaussian_errors(500, 12);
  const auto quantile = gaussian_errors(19, 13);
  const auto steps = fit_step_uncertainty(fit, quantile, CalibrationOptions{});
  const CoverageReport c = coverage(quantile, steps);
  EXPECT_EQ(c.inside_fraction[5], 1.0);
}

TEST(Calibration, RegionIsTheEllipseOfTheSameCovarianceAndRadius) {
  const StepUncertainty u{{4.0, 0.5, 1.0}, 2.0, {1.0, -0.5}};
  const Ellipse e = ellipse_from_uncertainty(u, {10.0, 3.0});
  EXPECT_DOUBLE_EQ(e.centre.x, 11.0);
  EXPECT_DOUBLE_EQ(e.centre.y, 2.5);
  EXPECT_NEAR(area_m2(u), M_PI * e.semi_major_m * e.semi_minor_m, 1e-9);
  // A point on the boundary along the major axis is inside; a little further is not.
  const RoadPoint2 edge{u.bias.s_m + 0.999 * e.semi_major_m * std::cos(e.angle_rad),
                        u.bias.d_m + 0.999 * e.semi_major_m * std::sin(e.angle_rad)};
  EXPECT_TRUE(inside(u, edge));
  EXPECT_FALSE(inside(u, {edge.s_m * 1.01 + 0.01, edge.d_m * 1.01}));
}

TEST(Calibration, FileRoundTripAndNamedErrors) {
  Calibration c;
  c.predictor = "teacher.pt";
  c.model_checksum = "0123456789abcdef";
  c.data_source = "runs/calib";
  c.samples_fit = 10;
  c.samples_quantile = 11;
  c.steps = fit_step_uncertainty(gaussian_errors(100, 14), gaussian_errors(100, 15), c.options);
  const Calibration back = calibration_from_json(to_json(c), "c.json");
  EXPECT_EQ(back.predictor, "teacher.pt");
  EXPECT_EQ(back.model_checksum, c.model_checksum);
  EXPECT_EQ(back.options.method, CalibrationMethod::kConformalPerStep);
  ASSERT_EQ(back.steps.size(), c.steps.size());
  EXPECT_DOUBLE_EQ(back.steps[7].radius, c.steps[7].radius);
  EXPECT_DOUBLE_EQ(back.steps[7].covariance.sd, c.steps[7].covariance.sd);

  auto message = [](const std::string& text) {
    try {
      calibration_from_json(text, "bad.json");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("{").find("bad.json: not a calibration file"), std::string::npos);
  EXPECT_NE(message(R"({"format": "iaplan-dataset"})").find("'format'"), std::string::npos);
  std::string text = to_json(c);
  text.replace(text.find("\"radius\""), 8, "\"radiux\"");
  EXPECT_NE(message(text).find("steps[0]"), std::string::npos) << message(text);
  std::string method = to_json(c);
  method.replace(method.find("conformal_per_step"), 18, "magic");
  EXPECT_NE(message(method).find("'magic' is not a calibration method"), std::string::npos) << message(method);
}

// Two speed classes whose errors differ by a factor 3 (a slow and a fast road). A pooled fit sizes one region
// for the mix: it over-covers the quiet class and under-covers the other. The Mondrian fit (speed edges) gives
// each class its own regions, and each holds the stated coverage on held-out errors of its class.
std::vector<TrajectoryError> scaled(std::vector<TrajectoryError> errors, double factor) {
  for (auto& e : errors) {
    for (auto& p : e) {
      p = {p.s_m * factor, p.d_m * factor};
    }
  }
  return errors;
}

TEST(Calibration, SpeedClassesHoldTheCoveragePerClassWhereThePooledFitDoesNot) {
  const auto slow_fit = gaussian_errors(2000, 21);
  const auto slow_quantile = gaussian_errors(2000, 22);
  const auto fast_fit = scaled(gaussian_errors(2000, 23), 3.0);
  const auto fast_quantile = scaled(gaussian_errors(2000, 24), 3.0);
  std::vector<TrajectoryError> fit = slow_fit;
  fit.insert(fit.end(), fast_fit.begin(), fast_fit.end());
  std::vector<TrajectoryError> quantile = slow_quantile;
  quantile.insert(quantile.end(), fast_quantile.begin(), fast_quantile.end());
  std::vector<double> fit_speed(fit.size(), 16.0);
  std::fill(fit_speed.begin() + 2000, fit_speed.end(), 30.0);
  const std::vector<double>& quantile_speed = fit_speed;

  CalibrationOptions options;
  options.speed_limit_edges_mps = {24.0};  // speed limits: the slow road 16, the fast one 30 m/s
  Calibration c;
  fit_calibration(fit, fit_speed, quantile, quantile_speed, options, "test", c);
  ASSERT_EQ(c.speed_classes.size(), 2U);
  EXPECT_EQ(c.speed_classes[0].samples_fit, 2000);
  EXPECT_DOUBLE_EQ(c.speed_classes[1].min_speed_limit_mps, 24.0);
  EXPECT_TRUE(std::isinf(c.speed_classes[1].max_speed_limit_mps));

  const ErrorRegions regions = error_regions(c);
  const auto slow_test = gaussian_errors(4000, 25);
  const auto fast_test = scaled(gaussian_errors(4000, 26), 3.0);
  for (int k : {0, 12, 24}) {
    EXPECT_NEAR(coverage(slow_test, regions.for_speed_limit(10.0)).inside_fraction[k], 0.95, 0.015) << k;
    EXPECT_NEAR(coverage(fast_test, regions.for_speed_limit(30.0)).inside_fraction[k], 0.95, 0.015) << k;
    EXPECT_GT(coverage(slow_test, c.steps).inside_fraction[k], 0.985) << k;  // pooled: the wrong size per class
    EXPECT_LT(coverage(fast_test, c.steps).inside_fraction[k], 0.93) << k;
  }
  // The boundary belongs to the upper class; a non-finite speed gets the pooled regions.
  EXPECT_EQ(regions.speed_class(23.999), 0);
  EXPECT_EQ(regions.speed_class(24.0), 1);
  EXPECT_EQ(&regions.for_speed_limit(std::nan("")), &regions.pooled);

  // Mixed regions: the coverage of each error against its own set, weighted by the errors.
  std::vector<TrajectoryError> both = slow_test;
  both.insert(both.end(), fast_test.begin(), fast_test.end());
  std::vector<int> set_of(both.size(), 0);
  std::fill(set_of.begin() + 4000, set_of.end(), 1);
  const CoverageReport mixed = coverage(both, regions.classes, set_of);
  EXPECT_EQ(mixed.samples, 8000);
  EXPECT_NEAR(mixed.inside_fraction[5],
              0.5 * (coverage(slow_test, regions.classes[0]).inside_fraction[5] +
                     coverage(fast_test, regions.classes[1]).inside_fraction[5]),
              1e-12);

  // Round trip: version 2 with the classes; a class too small to calibrate is refused naming it.
  c.predictor = "student.pt";
  const std::string text = to_json(c);
  EXPECT_NE(text.find("\"version\": 2"), std::string::npos);
  const Calibration back = calibration_from_json(text, "c.json");
  ASSERT_EQ(back.speed_classes.size(), 2U);
  EXPECT_EQ(back.options.speed_limit_edges_mps, std::vector<double>{24.0});
  EXPECT_DOUBLE_EQ(back.speed_classes[1].steps[9].radius, c.speed_classes[1].steps[9].radius);
  EXPECT_TRUE(std::isinf(back.speed_classes[1].max_speed_limit_mps));
  options.speed_limit_edges_mps = {24.0, 40.0};
  try {
    fit_calibration(fit, fit_speed, quantile, quantile_speed, options, "logs X", c);
    ADD_FAILURE() << "an empty speed class was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("logs X: speed class [40, inf) m/s has 0 fit"), std::string::npos) << e.what();
  }
  options.speed_limit_edges_mps = {24.0, 20.0};
  EXPECT_THROW(fit_calibration(fit, fit_speed, quantile, quantile_speed, options, "x", c), InputError);
  std::string bad = text;
  const std::string key = "\"speed_limit_edges_mps\": [";
  bad.replace(bad.find(key), key.size(), key + "-3, ");
  try {
    calibration_from_json(bad, "bad.json");
    ADD_FAILURE() << "a negative edge was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.json: 'speed_limit_edges_mps'"), std::string::npos) << e.what();
  }
}

TEST(Calibration, WithoutSpeedClassesTheFileStaysVersionOne) {
  Calibration c;
  c.predictor = "cv";
  fit_calibration(gaussian_errors(100, 31), std::vector<double>(100, 5.0), gaussian_errors(100, 32),
                  std::vector<double>(100, 5.0), c.options, "x", c);
  EXPECT_TRUE(c.speed_classes.empty());
  EXPECT_NE(to_json(c).find("\"version\": 1"), std::string::npos);
  const ErrorRegions r = error_regions(c);
  EXPECT_TRUE(r.classes.empty());
  EXPECT_EQ(&r.for_speed_limit(30.0), &r.pooled);
}

}  // namespace
}  // namespace iaplan::uq
