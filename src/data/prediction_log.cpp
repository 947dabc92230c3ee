#include "iaplan/data/prediction_log.hpp"
#include "data/csv_cells.hpp"

#include "iaplan/common/error.hpp"
#include "iaplan/common/files.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

namespace iaplan::data {
namespace {

constexpr const char* kHeader =
    "time_s,hdv_id,predictor,origin_s_m,step,horizon_s,pred_s_m,pred_d_m,pred_x_m,pred_y_m,centre_s_m,centre_d_m,"
    "cov_ss_m2,cov_sd_m2,cov_dd_m2,radius,semi_major_m,semi_minor_m,angle_rad";
constexpr int kColumns = 19;

std::vector<std::string> split(const std::string& line) { return split_csv_line(line); }

}  // namespace

std::filesystem::path prediction_log_path(const std::filesystem::path& run_dir, const std::string& name) {
  return run_dir / "predictions" / (name + ".csv");
}

std::string prediction_log_csv(const std::vector<std::pair<double, PredictionRecord>>& records,
                               const RoadGeometry& road) {
  std::string out = std::string(kHeader) + "\n";
  char line[512];
  for (const auto& [time_s, r] : records) {
    for (int k = 0; k < kHorizonPoints; ++k) {
      const RoadPoint2& p = r.predicted[k];
      const Point2 w = road.reference.to_world(r.origin_s_m + p.s_m, p.d_m);
      int n = std::snprintf(line, sizeof line, "%.2f,%s,%s,%.4f,%d,%.1f,%.4f,%.4f,%.4f,%.4f,", time_s, r.hdv_id.c_str(),
                            r.predictor.c_str(), r.origin_s_m, k + 1, (k + 1) * kPredictorStep_s, p.s_m, p.d_m, w.x_m,
                            w.y_m);
      if (r.regions.size() == static_cast<std::size_t>(kHorizonPoints)) {
        const StepUncertainty& u = r.regions[k];
        const Covariance2& c = u.covariance;
        const double mean = 0.5 * (c.ss + c.dd);
        const double root = std::hypot(0.5 * (c.ss - c.dd), c.sd);
        const double major = u.radius * std::sqrt(std::max(0.0, mean + root));
        const double minor = u.radius * std::sqrt(std::max(0.0, mean - root));
        const double angle = 0.5 * std::atan2(2.0 * c.sd, c.ss - c.dd);
        std::snprintf(line + n, sizeof line - n, "%.4f,%.4f,%.6f,%.6f,%.6f,%.6f,%.4f,%.4f,%.6f\n", p.s_m + u.bias.s_m,
                      p.d_m + u.bias.d_m, c.ss, c.sd, c.dd, u.radius, major, minor, angle);
      } else {
        std::snprintf(line + n, sizeof line - n, ",,,,,,,,\n");
      }
      out += line;
    }
  }
  return out;
}

std::vector<LoggedPrediction> read_prediction_log(const std::filesystem::path& path) {
  const std::string text = read_file(path);
  std::istringstream in(text);
  std::string line;
  if (!std::getline(in, line) || line != kHeader) {
    throw InputError(path.string() + ":1: expected the prediction-log header '" + std::string(kHeader) + "'");
  }
  std::vector<LoggedPrediction> out;
  int line_no = 1;
  int last_step = 0;
  const auto columns = split(kHeader);
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty()) {
      continue;
    }
    const auto cells = split(line);
    if (static_cast<int>(cells.size()) != kColumns) {
      throw InputError(path.string() + ":" + std::to_string(line_no) + ": expected " + std::to_string(kColumns) +
                       " columns, found " + std::to_string(cells.size()));
    }
    auto number = [&](int col) {
      const char* begin = cells[col].c_str();
      char* end = nullptr;
      errno = 0;
      const double v = std::strtod(begin, &end);
      if (end == begin || *end != '\0' || errno == ERANGE || !std::isfinite(v)) {
        throw InputError(path.string() + ":" + std::to_string(line_no) + ": column '" + columns[col] + "': '" +
                         cells[col] + "' is not a finite number");
      }
      return v;
    };
    const int step = static_cast<int>(number(4));
    if (step < 1 || step > kHorizonPoints) {
      throw InputError(path.string() + ":" + std::to_string(line_no) + ": column 'step': " + cells[4] +
                       " is not in 1.." + std::to_string(kHorizonPoints));
    }
    if (step == 1) {
      LoggedPrediction p;
      p.time_s = number(0);
      p.hdv_id = cells[1];
      p.predictor = cells[2];
      p.origin_s_m = number(3);
      out.push_back(p);
    } else if (out.empty() || step != last_step + 1) {
      throw InputError(path.string() + ":" + std::to_string(line_no) + ": step " + cells[4] + " follows step " +
                       std::to_string(last_step) + " (each instant lists steps 1.." + std::to_string(kHorizonPoints) +
                       " in order)");
    }
    last_step = step;
    LoggedPrediction& p = out.back();
    p.predicted[step - 1] = {number(6), number(7)};
    if (!cells[10].empty()) {
      StepUncertainty u;
      u.covariance = {number(12), number(13), number(14)};
      u.radius = number(15);
      u.bias = {number(10) - p.predicted[step - 1].s_m, number(11) - p.predicted[step - 1].d_m};
      if (static_cast<int>(p.regions.size()) != step - 1) {
        throw InputError(path.string() + ":" + std::to_string(line_no) + ": region of step " + cells[4] +
                         " out of order");
      }
      p.regions.push_back(u);
    }
  }
  return out;
}

}  // namespace iaplan::data
