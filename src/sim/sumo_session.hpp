#pragma once
// RAII over libsumo's one simulation per process (private to sim/). Loads on construction, closes on
// destruction; SUMO's exceptions propagate as std::exception from the constructor.

#include <string>
#include <vector>

namespace iaplan::sim {

class SumoSession {
 public:
  explicit SumoSession(const std::vector<std::string>& args);
  ~SumoSession();
  SumoSession(const SumoSession&) = delete;
  SumoSession& operator=(const SumoSession&) = delete;
};

/// SUMO command-line arguments for one episode; `car_following_model` is every vehicle type's default
/// (DriverConfig::car_following_model); `additional_path`, when not empty, an additional file to load (it
/// replaces the .sumocfg's additional files, which no shipped scenario has).
std::vector<std::string> sumo_arguments(const std::string& sumocfg, double step_length_s, unsigned seed,
                                        double lane_change_duration_s, double end_s, const std::string& fcd_path,
                                        const std::string& car_following_model,
                                        const std::string& additional_path = "");

}  // namespace iaplan::sim
