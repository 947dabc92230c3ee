#include "sim/sumo_session.hpp"

#include <libsumo/libsumo.h>

#include <cstdio>
#include <cstdlib>
#include <sstream>

namespace iaplan::sim {
namespace {
std::string number(double v) {
  std::ostringstream out;
  out.precision(10);
  out << v;
  return out.str();
}
}  // namespace

SumoSession::SumoSession(const std::vector<std::string>& args) {
  // SUMO validates XML against schemas under SUMO_HOME; without it, it tries slow website lookups.
  ::setenv("SUMO_HOME", "/usr/share/sumo", 0);
  if (libsumo::Simulation::isLoaded()) {
    libsumo::Simulation::close();
  }
  libsumo::Simulation::load(args);
}

SumoSession::~SumoSession() {
  try {
    if (libsumo::Simulation::isLoaded()) {
      libsumo::Simulation::close();
    }
  } catch (...) {  // NOLINT(bugprone-empty-catch): nothing sensible to do in a destructor
  }
}

std::vector<std::string> sumo_arguments(const std::string& sumocfg, double step_length_s, unsigned seed,
                                        double lane_change_duration_s, double end_s, const std::string& fcd_path,
                                        const std::string& car_following_model, const std::string& additional_path) {
  std::vector<std::string> args = {"-c",
                                   sumocfg,
                                   "--step-length",
                                   number(step_length_s),
                                   "--seed",
                                   std::to_string(seed),
                                   "--begin",
                                   "0",
                                   "--end",
                                   number(end_s),
                                   "--no-step-log",
                                   "true",
                                   "--no-warnings",
                                   "true",
                                   "--duration-log.disable",
                                   "true",
                                   "--collision.action",
                                   "warn",
                                   "--collision.check-junctions",
                                   "true",
                                   "--collision.mingap-factor",
                                   "0",
                                   "--time-to-teleport",
                                   "-1",
                                   "--lanechange.duration",
                                   number(lane_change_duration_s),
                                   "--default.carfollowmodel",
                                   car_following_model};
  if (!additional_path.empty()) {
    args.emplace_back("--additional-files");
    args.push_back(additional_path);
  }
  if (!fcd_path.empty()) {
    args.emplace_back("--fcd-output");
    args.push_back(fcd_path);
  }
  return args;
}

}  // namespace iaplan::sim
