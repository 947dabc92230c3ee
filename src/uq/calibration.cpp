#include "iaplan/uq/calibration.hpp"

#include "iaplan/common/error.hpp"
#include "iaplan/common/files.hpp"
#include "iaplan/uq/ellipse.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace iaplan::uq {
namespace {

using nlohmann::json;

constexpr double kRegularisation_m2 = 1e-6;  // keeps a covariance invertible when one error component is constant

struct Moments {
  RoadPoint2 mean;
  Covariance2 cov;
};

// Mean and covariance (or, centred = false, the second moment about zero) of the given steps' errors.
Moments moments(const std::vector<TrajectoryError>& errors, int first_step, int last_step, bool centred) {
  Moments m;
  double n = 0.0;
  for (const auto& e : errors) {
    for (int k = first_step; k <= last_step; ++k) {
      m.mean.s_m += e[k].s_m;
      m.mean.d_m += e[k].d_m;
      n += 1.0;
    }
  }
  m.mean.s_m /= n;
  m.mean.d_m /= n;
  const RoadPoint2 about = centred ? m.mean : RoadPoint2{};
  for (const auto& e : errors) {
    for (int k = first_step; k <= last_step; ++k) {
      const double ds = e[k].s_m - about.s_m;
      const double dd = e[k].d_m - about.d_m;
      m.cov.ss += ds * ds;
      m.cov.sd += ds * dd;
      m.cov.dd += dd * dd;
    }
  }
  const double denom = centred ? n - 1.0 : n;
  m.cov.ss = m.cov.ss / denom + kRegularisation_m2;
  m.cov.sd /= denom;
  m.cov.dd = m.cov.dd / denom + kRegularisation_m2;
  if (!centred) {
    m.mean = {};
  }
  return m;
}

double mahalanobis(const StepUncertainty& u, RoadPoint2 e) {
  const double ds = e.s_m - u.bias.s_m;
  const double dd = e.d_m - u.bias.d_m;
  const Covariance2& c = u.covariance;
  const double det = c.ss * c.dd - c.sd * c.sd;
  if (!(det > 0.0)) {
    return std::numeric_limits<double>::infinity();
  }
  return std::sqrt((c.dd * ds * ds - 2.0 * c.sd * ds * dd + c.ss * dd * dd) / det);
}

// The split-conformal quantile: the ⌈(n + 1) c⌉-th smallest score (the largest when that exceeds n).
double conformal_quantile(std::vector<double> scores, double confidence) {
  const auto n = static_cast<std::int64_t>(scores.size());
  auto rank = static_cast<std::int64_t>(std::ceil(static_cast<double>(n + 1) * confidence));
  rank = std::clamp<std::int64_t>(rank, 1, n);
  std::nth_element(scores.begin(), scores.begin() + (rank - 1), scores.end());
  return scores[static_cast<std::size_t>(rank - 1)];
}

json uncertainty_json(const StepUncertainty& u) {
  return {{"covariance_m2", {u.covariance.ss, u.covariance.sd, u.covariance.dd}},
          {"radius", u.radius},
          {"bias_m", {u.bias.s_m, u.bias.d_m}}};
}

// The kHorizonPoints regions of a "steps" array; `key` names it in errors.
std::vector<StepUncertainty> parse_steps(const json& steps, const std::string& source, const std::string& key) {
  if (!steps.is_array() || steps.size() != static_cast<std::size_t>(kHorizonPoints)) {
    throw InputError(source + ": '" + key + "' must hold " + std::to_string(kHorizonPoints) + " entries");
  }
  std::vector<StepUncertainty> out;
  for (std::size_t k = 0; k < steps.size(); ++k) {
    const std::string where = key + "[" + std::to_string(k) + "]";
    try {
      const auto cov = steps[k].at("covariance_m2").get<std::vector<double>>();
      const auto bias = steps[k].at("bias_m").get<std::vector<double>>();
      StepUncertainty s;
      if (cov.size() != 3 || bias.size() != 2) {
        throw InputError(source + ": '" + where + "': covariance_m2 needs 3 numbers (ss, sd, dd), bias_m 2 (s, d)");
      }
      s.covariance = {cov[0], cov[1], cov[2]};
      s.bias = {bias[0], bias[1]};
      s.radius = steps[k].at("radius").get<double>();
      const double det = cov[0] * cov[2] - cov[1] * cov[1];
      if (!std::isfinite(det) || !(cov[0] > 0.0) || !(det > 0.0) || !std::isfinite(s.radius) || !(s.radius > 0.0) ||
          !std::isfinite(bias[0]) || !std::isfinite(bias[1])) {
        throw InputError(source + ": '" + where +
                         "': expected a positive-definite covariance, a positive radius and a finite bias");
      }
      out.push_back(s);
    } catch (const json::exception& e) {
      throw InputError(source + ": key '" + where + "' missing or malformed (" + e.what() + ")");
    }
  }
  return out;
}

}  // namespace

const char* to_string(CalibrationMethod method) {
  switch (method) {
    case CalibrationMethod::kConformalPerStep:
      return "conformal_per_step";
    case CalibrationMethod::kGaussianPerStep:
      return "gaussian_per_step";
    case CalibrationMethod::kPaperSingle:
      return "paper_single";
  }
  return "unknown";
}

const char* to_string(BiasHandling bias) { return bias == BiasHandling::kShiftCentre ? "shift_centre" : "in_radius"; }

CalibrationMethod parse_calibration_method(const std::string& text, const std::string& what) {
  for (auto m :
       {CalibrationMethod::kConformalPerStep, CalibrationMethod::kGaussianPerStep, CalibrationMethod::kPaperSingle}) {
    if (text == to_string(m)) {
      return m;
    }
  }
  throw InputError(what + ": '" + text + "' is not a calibration method (conformal_per_step, gaussian_per_step, " +
                   "paper_single)");
}

BiasHandling parse_bias_handling(const std::string& text, const std::string& what) {
  for (auto b : {BiasHandling::kShiftCentre, BiasHandling::kInRadius}) {
    if (text == to_string(b)) {
      return b;
    }
  }
  throw InputError(what + ": '" + text + "' is not a bias handling (shift_centre, in_radius)");
}

std::vector<StepUncertainty> fit_step_uncertainty(const std::vector<TrajectoryError>& fit,
                                                  const std::vector<TrajectoryError>& quantile,
                                                  const CalibrationOptions& options) {
  const bool centred = options.bias == BiasHandling::kShiftCentre;
  const double gaussian_radius = std::sqrt(chi_square_2dof(options.confidence));
  std::vector<StepUncertainty> steps(kHorizonPoints);
  if (options.method == CalibrationMethod::kPaperSingle) {
    const Moments m = moments(fit, 0, kHorizonPoints - 1, false);
    for (auto& s : steps) {
      s.covariance = m.cov;
      s.radius = gaussian_radius;
    }
    return steps;
  }
  for (int k = 0; k < kHorizonPoints; ++k) {
    const Moments m = moments(fit, k, k, centred);
    StepUncertainty& s = steps[k];
    s.covariance = m.cov;
    s.bias = m.mean;
    s.radius = gaussian_radius;
    if (options.method == CalibrationMethod::kConformalPerStep) {
      std::vector<double> scores;
      scores.reserve(quantile.size());
      for (const auto& e : quantile) {
        scores.push_back(mahalanobis(s, e[k]));
      }
      s.radius = conformal_quantile(std::move(scores), options.confidence);
    }
  }
  return steps;
}

std::vector<StepUncertainty> gaussian_regions(const std::vector<Covariance2>& covariances, double confidence) {
  std::vector<StepUncertainty> steps;
  steps.reserve(covariances.size());
  for (const Covariance2& c : covariances) {
    steps.push_back({c, std::sqrt(chi_square_2dof(confidence)), {}});
  }
  return steps;
}

ErrorRegions error_regions(const Calibration& calibration) {
  ErrorRegions r;
  r.pooled = calibration.steps;
  if (!calibration.speed_classes.empty()) {
    r.speed_limit_edges_mps = calibration.options.speed_limit_edges_mps;
    for (const SpeedClassCalibration& c : calibration.speed_classes) {
      r.classes.push_back(c.steps);
    }
  }
  return r;
}

void check_speed_edges(const std::vector<double>& edges_mps, const std::string& what) {
  for (std::size_t i = 0; i < edges_mps.size(); ++i) {
    const double e = edges_mps[i];
    if (!std::isfinite(e) || !(e > 0.0) || (i > 0 && !(e > edges_mps[i - 1]))) {
      char value[64];
      std::snprintf(value, sizeof value, "%g", e);
      throw InputError(what + ": speed edge " + std::to_string(i + 1) + " (" + value +
                       " m/s): expected finite, positive and strictly ascending edges [m/s]");
    }
  }
}

void fit_calibration(const std::vector<TrajectoryError>& fit, const std::vector<double>& fit_speed_limit_mps,
                     const std::vector<TrajectoryError>& quantile, const std::vector<double>& quantile_speed_limit_mps,
                     const CalibrationOptions& options, const std::string& what, Calibration& out) {
  check_speed_edges(options.speed_limit_edges_mps, what);
  out.options = options;
  out.samples_fit = static_cast<std::int64_t>(fit.size());
  out.samples_quantile = static_cast<std::int64_t>(quantile.size());
  out.steps = fit_step_uncertainty(fit, quantile, options);
  out.speed_classes.clear();
  if (options.speed_limit_edges_mps.empty()) {
    return;
  }
  ErrorRegions classes;
  classes.speed_limit_edges_mps = options.speed_limit_edges_mps;
  classes.classes.resize(options.speed_limit_edges_mps.size() + 1);
  const std::size_t n_classes = classes.classes.size();
  std::vector<std::vector<TrajectoryError>> class_fit(n_classes);
  std::vector<std::vector<TrajectoryError>> class_quantile(n_classes);
  for (std::size_t i = 0; i < fit.size(); ++i) {
    class_fit[static_cast<std::size_t>(classes.speed_class(fit_speed_limit_mps[i]))].push_back(fit[i]);
  }
  for (std::size_t i = 0; i < quantile.size(); ++i) {
    class_quantile[static_cast<std::size_t>(classes.speed_class(quantile_speed_limit_mps[i]))].push_back(quantile[i]);
  }
  const bool conformal = options.method == CalibrationMethod::kConformalPerStep;
  for (std::size_t c = 0; c < n_classes; ++c) {
    SpeedClassCalibration sc;
    sc.min_speed_limit_mps = c == 0 ? 0.0 : options.speed_limit_edges_mps[c - 1];
    sc.max_speed_limit_mps =
        c + 1 < n_classes ? options.speed_limit_edges_mps[c] : std::numeric_limits<double>::infinity();
    sc.samples_fit = static_cast<std::int64_t>(class_fit[c].size());
    sc.samples_quantile = static_cast<std::int64_t>(class_quantile[c].size());
    if (sc.samples_fit < kMinClassSamples || (conformal && sc.samples_quantile < kMinClassSamples)) {
      char range[96];
      std::snprintf(range, sizeof range, "[%g, %g) m/s", sc.min_speed_limit_mps, sc.max_speed_limit_mps);
      throw InputError(what + ": speed class " + range + " has " + std::to_string(sc.samples_fit) + " fit and " +
                       std::to_string(sc.samples_quantile) + " quantile errors; each class needs at least " +
                       std::to_string(kMinClassSamples) + " in each half (use fewer speed edges or more data)");
    }
    sc.steps = fit_step_uncertainty(class_fit[c], class_quantile[c], options);
    out.speed_classes.push_back(std::move(sc));
  }
}

bool inside(const StepUncertainty& step, RoadPoint2 error) { return mahalanobis(step, error) <= step.radius; }

double area_m2(const StepUncertainty& step) {
  const Covariance2& c = step.covariance;
  return M_PI * step.radius * step.radius * std::sqrt(std::max(0.0, c.ss * c.dd - c.sd * c.sd));
}

CoverageReport coverage(const std::vector<TrajectoryError>& errors, const std::vector<StepUncertainty>& steps) {
  CoverageReport r;
  r.samples = static_cast<std::int64_t>(errors.size());
  std::array<std::int64_t, kHorizonPoints> hits{};
  std::int64_t whole = 0;
  for (const auto& e : errors) {
    bool all = true;
    for (int k = 0; k < kHorizonPoints; ++k) {
      const bool in = inside(steps[k], e[k]);
      hits[k] += in ? 1 : 0;
      all = all && in;
    }
    whole += all ? 1 : 0;
  }
  const double n = std::max<double>(1.0, static_cast<double>(r.samples));
  for (int k = 0; k < kHorizonPoints; ++k) {
    r.inside_fraction[k] = static_cast<double>(hits[k]) / n;
    r.area_m2[k] = area_m2(steps[k]);
    r.mean_area_m2 += r.area_m2[k] / kHorizonPoints;
  }
  r.whole_trajectory = static_cast<double>(whole) / n;
  return r;
}

CoverageReport coverage(const std::vector<TrajectoryError>& errors,
                        const std::vector<std::vector<StepUncertainty>>& region_sets, const std::vector<int>& set_of) {
  CoverageReport total;
  std::array<double, kHorizonPoints> hits{};
  double whole = 0.0;
  for (std::size_t set = 0; set < region_sets.size(); ++set) {
    std::vector<TrajectoryError> members;
    for (std::size_t i = 0; i < errors.size(); ++i) {
      if (set_of[i] == static_cast<int>(set)) {
        members.push_back(errors[i]);
      }
    }
    if (members.empty()) {
      continue;
    }
    const CoverageReport r = coverage(members, region_sets[set]);
    const auto n = static_cast<double>(r.samples);
    total.samples += r.samples;
    for (int k = 0; k < kHorizonPoints; ++k) {
      hits[k] += r.inside_fraction[k] * n;
      total.area_m2[k] += r.area_m2[k] * n;
    }
    whole += r.whole_trajectory * n;
  }
  const double n = std::max<double>(1.0, static_cast<double>(total.samples));
  for (int k = 0; k < kHorizonPoints; ++k) {
    total.inside_fraction[k] = hits[k] / n;
    total.area_m2[k] /= n;
    total.mean_area_m2 += total.area_m2[k] / kHorizonPoints;
  }
  total.whole_trajectory = whole / n;
  return total;
}

std::string to_json(const Calibration& c) {
  json steps = json::array();
  for (const auto& s : c.steps) {
    steps.push_back(uncertainty_json(s));
  }
  json j = {{"format", "iaplan-calibration"},    {"version", c.speed_classes.empty() ? 1 : 2},
            {"predictor", c.predictor},          {"model_checksum", c.model_checksum},
            {"data_source", c.data_source},      {"method", to_string(c.options.method)},
            {"bias", to_string(c.options.bias)}, {"confidence", c.options.confidence},
            {"samples_fit", c.samples_fit},      {"samples_quantile", c.samples_quantile},
            {"step_s", kPredictorStep_s},        {"steps", steps}};
  if (!c.speed_classes.empty()) {  // version 2: regions per speed class (older builds refuse the file)
    j["speed_limit_edges_mps"] = c.options.speed_limit_edges_mps;
    json classes = json::array();
    for (const SpeedClassCalibration& sc : c.speed_classes) {
      json class_steps = json::array();
      for (const auto& s : sc.steps) {
        class_steps.push_back(uncertainty_json(s));
      }
      classes.push_back({{"min_speed_limit_mps", sc.min_speed_limit_mps},
                         {"max_speed_limit_mps",
                          std::isfinite(sc.max_speed_limit_mps) ? json(sc.max_speed_limit_mps) : json(nullptr)},
                         {"samples_fit", sc.samples_fit},
                         {"samples_quantile", sc.samples_quantile},
                         {"steps", class_steps}});
    }
    j["speed_classes"] = classes;
  }
  return j.dump(1) + "\n";
}

Calibration calibration_from_json(const std::string& text, const std::string& source) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    throw InputError(source + ": not a calibration file (invalid JSON: " + e.what() + ")");
  }
  Calibration c;
  std::string key;
  int version = 0;
  try {
    key = "format";
    if (!j.is_object() || j.at(key).get<std::string>() != "iaplan-calibration") {
      throw InputError(source + ": not a calibration file ('format' must be \"iaplan-calibration\")");
    }
    key = "version";
    version = j.at(key).get<int>();
    if (version != 1 && version != 2) {
      throw InputError(source + ": unsupported calibration version " + j.at(key).dump() +
                       " (this build reads 1 and 2)");
    }
    key = "predictor";
    c.predictor = j.at(key).get<std::string>();
    key = "model_checksum";
    c.model_checksum = j.at(key).get<std::string>();
    key = "data_source";
    c.data_source = j.value(key, std::string());
    key = "method";
    c.options.method = parse_calibration_method(j.at(key).get<std::string>(), source + ": 'method'");
    key = "bias";
    c.options.bias = parse_bias_handling(j.at(key).get<std::string>(), source + ": 'bias'");
    key = "confidence";
    c.options.confidence = j.at(key).get<double>();
    key = "samples_fit";
    c.samples_fit = j.at(key).get<std::int64_t>();
    key = "samples_quantile";
    c.samples_quantile = j.at(key).get<std::int64_t>();
    key = "steps";
    c.steps = parse_steps(j.at(key), source, key);
    if (version == 2) {
      key = "speed_limit_edges_mps";
      c.options.speed_limit_edges_mps = j.at(key).get<std::vector<double>>();
      check_speed_edges(c.options.speed_limit_edges_mps, source + ": 'speed_limit_edges_mps'");
      if (c.options.speed_limit_edges_mps.empty()) {
        throw InputError(source + ": version 2 needs at least one speed edge in 'speed_limit_edges_mps'");
      }
      key = "speed_classes";
      const json& classes = j.at(key);
      if (!classes.is_array() || classes.size() != c.options.speed_limit_edges_mps.size() + 1) {
        throw InputError(source + ": 'speed_classes' must hold one entry more than 'speed_limit_edges_mps' (" +
                         std::to_string(c.options.speed_limit_edges_mps.size() + 1) + ")");
      }
      for (std::size_t i = 0; i < classes.size(); ++i) {
        key = "speed_classes[" + std::to_string(i) + "]";
        SpeedClassCalibration sc;
        sc.min_speed_limit_mps = i == 0 ? 0.0 : c.options.speed_limit_edges_mps[i - 1];
        sc.max_speed_limit_mps =
            i + 1 < classes.size() ? c.options.speed_limit_edges_mps[i] : std::numeric_limits<double>::infinity();
        sc.samples_fit = classes[i].at("samples_fit").get<std::int64_t>();
        sc.samples_quantile = classes[i].at("samples_quantile").get<std::int64_t>();
        sc.steps = parse_steps(classes[i].at("steps"), source, key + ".steps");
        c.speed_classes.push_back(std::move(sc));
      }
    }
  } catch (const json::exception& e) {
    throw InputError(source + ": key '" + key + "' missing or malformed (" + e.what() + ")");
  }
  return c;
}

Calibration read_calibration(const std::string& path) { return calibration_from_json(read_file(path), path); }

}  // namespace iaplan::uq
