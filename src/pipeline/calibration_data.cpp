#include "iaplan/pipeline/calibration_data.hpp"

#include "iaplan/common/error.hpp"
#include "iaplan/common/files.hpp"
#include "iaplan/data/episode_csv.hpp"
#include "iaplan/data/prediction_log.hpp"
#include "iaplan/data/run_output.hpp"
#include "iaplan/plan/constant_velocity_predictor.hpp"
#include "iaplan/predict/transformer_predictor.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace iaplan::pipeline {
namespace {

namespace fs = std::filesystem;

constexpr std::int64_t kChunk = 512;

void append_errors(const PredictionResult& r, const predict::Dataset& data, std::int64_t first, int episode,
                   DatasetErrors& out) {
  for (std::size_t j = 0; j < r.hdv.size(); ++j) {
    const PredictedPath truth = predict::target_future_of(data, first + static_cast<std::int64_t>(j));
    uq::TrajectoryError e;
    for (int k = 0; k < kHorizonPoints; ++k) {
      e[k] = {truth[k].s_m - r.hdv[j][k].s_m, truth[k].d_m - r.hdv[j][k].d_m};
    }
    out.errors.push_back(e);
    out.episode.push_back(episode);
    out.speed_limit_mps.push_back(hdv_speed_limit_mps(predict::scene_of(data, first + static_cast<std::int64_t>(j))));
  }
}

// The split-conformal halves: errors of even episodes fit covariance and bias, those of odd ones the radius
// (the other methods fit on both), each with the speed limit its speed class is chosen by.
struct Halves {
  std::vector<uq::TrajectoryError> fit;
  std::vector<uq::TrajectoryError> quantile;
  std::vector<double> fit_speed;
  std::vector<double> quantile_speed;

  void add(int episode, const uq::TrajectoryError& e, double speed_limit_mps) {
    const bool even = episode % 2 == 0;
    (even ? fit : quantile).push_back(e);
    (even ? fit_speed : quantile_speed).push_back(speed_limit_mps);
  }
  /// Joins the halves for the methods without a conformal radius; whether enough errors remain.
  bool finish(const uq::CalibrationOptions& options) {
    const bool conformal = options.method == uq::CalibrationMethod::kConformalPerStep;
    if (!conformal) {
      fit.insert(fit.end(), quantile.begin(), quantile.end());
      fit_speed.insert(fit_speed.end(), quantile_speed.begin(), quantile_speed.end());
      quantile.clear();
      quantile_speed.clear();
    }
    return fit.size() >= 3 && (!conformal || !quantile.empty());
  }
  void fit_into(uq::Calibration& c, const uq::CalibrationOptions& options, const std::string& what) const {
    uq::fit_calibration(fit, fit_speed, quantile, quantile_speed, options, what, c);
  }
};

bool same_regions(const std::vector<StepUncertainty>& a, const std::vector<StepUncertainty>& b) {
  return std::equal(a.begin(), a.end(), b.begin(), b.end(), [](const StepUncertainty& x, const StepUncertainty& y) {
    return x.radius == y.radius && x.covariance.ss == y.covariance.ss && x.covariance.sd == y.covariance.sd &&
           x.covariance.dd == y.covariance.dd && x.bias.s_m == y.bias.s_m && x.bias.d_m == y.bias.d_m;
  });
}

bool same_directory(const std::string& a, const std::string& b) {
  std::error_code ec;
  return !a.empty() && !b.empty() && fs::equivalent(a, b, ec);
}

}  // namespace

DatasetErrors prediction_errors(const PredictorFiles& files, const predict::Dataset& data) {
  DatasetErrors out;
  out.errors.reserve(static_cast<std::size_t>(data.samples()));
  const bool cv = files.model.empty() || files.model == "constant_velocity";
  std::unique_ptr<predict::TransformerPredictor> model;
  if (!cv) {
    model = predict::TransformerPredictor::load(files.model);
  }
  const plan::ConstantVelocityPredictor constant_velocity;
  for (std::size_t e = 0; e < data.episodes.size(); ++e) {
    const predict::DatasetEpisode& ep = data.episodes[e];
    for (std::int64_t first = ep.first_sample; first < ep.first_sample + ep.samples; first += kChunk) {
      const std::int64_t count = std::min(kChunk, ep.first_sample + ep.samples - first);
      if (cv) {
        for (std::int64_t i = first; i < first + count; ++i) {
          const PredictionResult r =
              constant_velocity.predict(predict::scene_of(data, i), {predict::ego_future_of(data, i)});
          if (!r.ok()) {
            throw std::runtime_error(data.source + ": constant velocity failed on record " + std::to_string(i) + ": " +
                                     r.message);
          }
          append_errors(r, data, i, static_cast<int>(e), out);
        }
      } else {
        const PredictionResult r = model->predict_records(data, first, count);
        if (!r.ok()) {
          throw std::runtime_error(files.model + " on " + data.source + " records " + std::to_string(first) +
                                   "..: " + r.message);
        }
        append_errors(r, data, first, static_cast<int>(e), out);
      }
    }
  }
  return out;
}

uq::Calibration calibrate(const PredictorFiles& files, const predict::Dataset& data,
                          const uq::CalibrationOptions& options) {
  const bool cv = files.model.empty() || files.model == "constant_velocity";
  if (!cv) {
    const auto model = predict::TransformerPredictor::load(files.model);
    const auto provenance = nlohmann::json::parse(model->training_json(), nullptr, false);
    if (provenance.is_object() && provenance.contains("data") &&
        same_directory(provenance["data"].get<std::string>(), data.source)) {
      throw InputError("calibration data '" + data.source + "' is the training data of '" + files.model +
                       "' (its training and early-stopping splits); calibrate on a data set the model has not seen, "
                       "e.g. 'iaplan generate' with another --seed");
    }
  }
  if (data.episodes.size() < 2) {
    throw InputError("calibration data '" + data.source + "' has " + std::to_string(data.episodes.size()) +
                     " episode(s); the split-conformal calibration needs at least 2");
  }
  const DatasetErrors all = prediction_errors(files, data);
  Halves halves;
  for (std::size_t i = 0; i < all.errors.size(); ++i) {
    halves.add(all.episode[i], all.errors[i], all.speed_limit_mps[i]);
  }
  if (!halves.finish(options)) {
    throw InputError("calibration data '" + data.source + "' has too few windows (" +
                     std::to_string(all.errors.size()) + ")");
  }
  uq::Calibration c;
  c.predictor = cv ? "constant_velocity" : fs::path(files.model).filename().string();
  c.model_checksum = cv ? "" : predictor_identity(files);
  c.data_source = data.source;
  halves.fit_into(c, options, "calibration data '" + data.source + "'");
  return c;
}

std::map<std::string, LoggedErrors> closed_loop_errors(const fs::path& run_dir) {
  const data::Manifest manifest = data::Manifest::read(run_dir);
  const fs::path road_path = run_dir / "road.json";
  const RoadGeometry road = RoadGeometry::from_json(read_file(road_path), road_path.string());
  std::map<std::string, LoggedErrors> out;
  int index = -1;
  for (const auto& entry : manifest.episodes) {
    ++index;
    const fs::path log_path = data::prediction_log_path(run_dir, entry.name);
    if (entry.status != "ok" || !fs::exists(log_path)) {
      continue;
    }
    // Positions of every vehicle by step number (time / 0.1 s).
    std::map<std::pair<std::string, long>, Point2> where;
    for (const VehicleRecord& r : data::read_episode_csv(data::episode_csv_path(run_dir, entry.name))) {
      where[{r.vehicle_id, std::lround(r.time_s / 0.1)}] = {r.x_m, r.y_m};
    }
    for (const data::LoggedPrediction& p : data::read_prediction_log(log_path)) {
      if (p.regions.size() != static_cast<std::size_t>(kHorizonPoints)) {
        continue;
      }
      uq::TrajectoryError e;
      bool complete = true;
      for (int k = 0; k < kHorizonPoints && complete; ++k) {
        const auto it = where.find({p.hdv_id, std::lround((p.time_s + (k + 1) * kPredictorStep_s) / 0.1)});
        complete = it != where.end();
        if (complete) {
          const Frenet f = road.reference.to_frenet(it->second);
          e[k] = {f.s_m - p.origin_s_m - p.predicted[k].s_m, f.d_m - p.predicted[k].d_m};
        }
      }
      const auto now = where.find({p.hdv_id, std::lround(p.time_s / 0.1)});
      if (complete && now != where.end()) {
        const Frenet at = road.reference.to_frenet(now->second);
        LoggedErrors& group = out[p.predictor];
        group.errors.push_back(e);
        group.episode.push_back(index);
        group.speed_limit_mps.push_back(road.lane(at.s_m, road.nearest_lane(at.s_m, at.d_m)).speed_limit_mps);
        const auto set =
            std::find_if(group.region_sets.begin(), group.region_sets.end(),
                         [&](const std::vector<StepUncertainty>& r) { return same_regions(r, p.regions); });
        group.region_of.push_back(static_cast<int>(set - group.region_sets.begin()));
        if (set == group.region_sets.end()) {
          group.region_sets.push_back(p.regions);
        }
      }
    }
  }
  return out;
}

uq::Calibration calibrate_on_logs(const PredictorFiles& files, const std::vector<fs::path>& runs,
                                  const uq::CalibrationOptions& options) {
  const bool cv = files.model.empty() || files.model == "constant_velocity";
  const std::string logged_name =
      cv ? std::string("constant_velocity") : "transformer:" + fs::path(files.model).filename().string();
  Halves halves;
  std::string sources;
  for (const fs::path& run : runs) {
    const std::map<std::string, LoggedErrors> logged = closed_loop_errors(run);
    const auto it = logged.find(logged_name);
    if (it == logged.end()) {
      std::string found;
      for (const auto& [name, unused] : logged) {
        found += (found.empty() ? "" : ", ") + name;
      }
      throw InputError("calibrate --logs '" + run.string() + "': no prediction of " + logged_name +
                       " with a complete 5 s future in its logs (found: " + (found.empty() ? "none" : found) +
                       "); run the pipeline policy with this predictor");
    }
    for (std::size_t i = 0; i < it->second.errors.size(); ++i) {
      halves.add(it->second.episode[i], it->second.errors[i], it->second.speed_limit_mps[i]);
    }
    sources += (sources.empty() ? "" : " + ") + run.string();
  }
  if (!halves.finish(options)) {
    throw InputError("calibrate --logs " + sources + ": too few logged predictions of " + logged_name + " (" +
                     std::to_string(halves.fit.size() + halves.quantile.size()) +
                     "; both even and odd episodes need some)");
  }
  uq::Calibration c;
  c.predictor = cv ? "constant_velocity" : fs::path(files.model).filename().string();
  c.model_checksum = cv ? "" : predictor_identity(files);
  c.data_source = "closed-loop logs: " + sources;
  halves.fit_into(c, options, "calibrate --logs " + sources);
  return c;
}

std::string coverage_markdown(const std::vector<std::pair<std::string, uq::CoverageReport>>& reports) {
  std::string md = "| step | horizon [s]";
  for (const auto& [name, r] : reports) {
    md += " | " + name + " inside | " + name + " area [m²]";
  }
  md += " |\n|---:|---:";
  for (std::size_t i = 0; i < reports.size(); ++i) {
    md += "|---:|---:";
  }
  md += "|\n";
  char cell[64];
  for (int k = 0; k < kHorizonPoints; ++k) {
    std::snprintf(cell, sizeof cell, "| %d | %.1f", k + 1, (k + 1) * kPredictorStep_s);
    md += cell;
    for (const auto& [name, r] : reports) {
      std::snprintf(cell, sizeof cell, " | %.3f | %.2f", r.inside_fraction[k], r.area_m2[k]);
      md += cell;
    }
    md += " |\n";
  }
  md += "| all steps | ";
  for (const auto& [name, r] : reports) {
    std::snprintf(cell, sizeof cell, " | %.3f (whole trajectory) | %.2f (mean)", r.whole_trajectory, r.mean_area_m2);
    md += cell;
  }
  md += " |\n| samples | ";
  for (const auto& [name, r] : reports) {
    md += " | " + std::to_string(r.samples) + " | ";
  }
  md += " |\n";
  return md;
}

}  // namespace iaplan::pipeline
