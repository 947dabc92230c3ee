#include "iaplan/sim/sim_config.hpp"

#include <filesystem>

namespace iaplan::sim {
namespace {

using config::Range;
using config::Section;

void read(Section& s, const std::string& key, Interval& v, Range range = {}) {
  s.read_interval(key, v.min, v.max, range);
}

void load(Section s, TargetResponseConfig& c) {
  s.read("yield_probability", c.yield_probability, Range::unit());
  s.read("contest_probability", c.contest_probability, Range::unit());
  s.read("range_m", c.range_m, Range::positive());
  s.read("lateral_speed_mps", c.lateral_speed_mps, Range::positive());
  read(s, "reaction_s", c.reaction_s, Range::non_negative());
  read(s, "duration_s", c.duration_s, Range::positive());
  read(s, "yield_headway_s", c.yield_headway_s, Range::positive());
  read(s, "contest_accel_mps2", c.contest_accel_mps2, Range::closed(0.0, 10.0));
  s.read("contest_tau_factor", c.contest_tau_factor, Range::closed(0.1, 1.0));
  if (c.yield_probability + c.contest_probability > 1.0) {
    s.error("contest_probability", "yield_probability + contest_probability <= 1");
  }
}

void load(Section s, ResponseChange& c) {
  s.read("tau_factor", c.tau_factor, Range::positive());
  s.read("min_gap_extra_m", c.min_gap_extra_m, Range::closed(-2.0, 20.0));
  s.read("lc_assertive_factor", c.lc_assertive_factor, Range::positive());
  s.read("lc_cooperative_factor", c.lc_cooperative_factor, Range::non_negative());
}

}  // namespace

void load(config::Section root, SimConfig& c, const std::string& config_dir) {
  root.read("seed", c.seed);

  auto sc = root.section("scenario");
  sc.read("sumocfg", c.scenario.sumocfg);
  sc.read("route_id", c.scenario.route_id);
  sc.read("duration_s", c.scenario.duration_s, Range::closed(1.0, 3600.0));
  sc.read("step_length_s", c.scenario.step_length_s, Range::closed(0.01, 1.0));
  sc.read("fcd_output", c.scenario.fcd_output);
  if (!c.scenario.sumocfg.empty() && std::filesystem::path(c.scenario.sumocfg).is_relative() && !config_dir.empty()) {
    c.scenario.sumocfg = (std::filesystem::path(config_dir) / c.scenario.sumocfg).lexically_normal().string();
  }

  auto me = root.section("metrics");
  me.read("in_lane_lateral_speed_mps", c.metrics.in_lane_lateral_speed_mps, Range::non_negative());
  me.read("ttc_cap_s", c.metrics.ttc_cap_s, Range::positive());

  auto en = root.section("encounter");
  en.read("mode", c.encounter.mode, {"av_hdv", "hdv_hdv"});
  en.read("av_driver", c.encounter.av_driver, {"plant", "sumo"});
  en.read("kind", c.encounter.kind, {"swap", "merge", "random", "lane_end"});
  auto le = en.section("lane_end");
  read(le, "distance_m", c.encounter.lane_end.distance_m, Range::closed(10.0, 5000.0));
  read(le, "platoon_vehicles", c.encounter.lane_end.platoon_vehicles, Range::closed(0.0, 40.0));
  read(le, "time_gap_s", c.encounter.lane_end.time_gap_s, Range::closed(0.3, 20.0));
  en.read("merge_probability", c.encounter.merge_probability, Range::unit());
  en.read("follow_probability", c.encounter.follow_probability, Range::unit());
  read(en, "follow_headway_s", c.encounter.follow_headway_s, Range::closed(0.0, 10.0));
  read(en, "follow_speed_ratio", c.encounter.follow_speed_ratio, Range::closed(0.1, 2.0));
  en.read("follow_cut_out_probability", c.encounter.follow_cut_out_probability, Range::unit());
  en.read("cut_in_probability", c.encounter.cut_in_probability, Range::unit());
  read(en, "cut_in_gap_m", c.encounter.cut_in_gap_m, Range::closed(0.0, 200.0));
  read(en, "cut_in_speed_ratio", c.encounter.cut_in_speed_ratio, Range::closed(0.1, 2.0));
  en.read("target_starts_at_desired_speed", c.encounter.target_starts_at_desired_speed);
  read(en, "start_s_m", c.encounter.start_s_m, Range::non_negative());
  read(en, "gap_m", c.encounter.gap_m, Range::closed(-200.0, 200.0));
  read(en, "speed_factor", c.encounter.speed_factor, Range::closed(0.0, 1.5));
  read(en, "ego_trigger_s", c.encounter.ego_trigger_s, Range::non_negative());
  read(en, "target_trigger_s", c.encounter.target_trigger_s, Range::non_negative());
  en.read("lane_change_request_s", c.encounter.lane_change_request_s, Range::positive());
  en.read("ego_lane_change_probability", c.encounter.ego_lane_change_probability, Range::unit());
  auto ea = en.section("ego_actions");
  ea.read("rate_per_s", c.encounter.ego_actions.rate_per_s, Range::closed(0.0, 10.0));
  ea.read("lane_change_probability", c.encounter.ego_actions.lane_change_probability, Range::unit());
  read(ea, "accel_mps2", c.encounter.ego_actions.accel_mps2, Range::closed(0.0, 10.0));
  read(ea, "duration_s", c.encounter.ego_actions.duration_s, Range::positive());
  ea.read("min_gap_s", c.encounter.ego_actions.min_gap_s, Range::non_negative());
  load(en.section("target_response"), c.encounter.target_response);

  auto dr = root.section("driver");
  read(dr, "speed_factor", c.driver.speed_factor, Range::closed(0.1, 2.0));
  read(dr, "sigma", c.driver.sigma, Range::unit());
  read(dr, "tau_s", c.driver.tau_s, Range::closed(0.1, 5.0));
  read(dr, "accel_mps2", c.driver.accel_mps2, Range::closed(0.1, 10.0));
  read(dr, "decel_mps2", c.driver.decel_mps2, Range::closed(0.1, 10.0));
  read(dr, "lc_assertive", c.driver.lc_assertive, Range::closed(0.01, 20.0));
  read(dr, "lc_cooperative", c.driver.lc_cooperative, Range::unit());
  read(dr, "lane_change_duration_s", c.driver.lane_change_duration_s, Range::closed(0.1, 20.0));
  dr.read("car_following_model", c.driver.car_following_model, {"Krauss", "EIDM"});
  read(dr, "reaction_s", c.driver.reaction_s, Range::closed(0.1, 3.0));

  auto bg = root.section("background");
  bg.read("vehicles", c.background.vehicles, Range::closed(0, 500));
  bg.read("min_spacing_m", c.background.min_spacing_m, Range::positive());
  bg.read("clear_zone_m", c.background.clear_zone_m, Range::non_negative());
  bg.read("span_m", c.background.span_m, Range::positive());
  auto bs = bg.section("speed_changes");
  bs.read("rate_per_s", c.background.speed_changes.rate_per_s, Range::closed(0.0, 10.0));
  read(bs, "accel_mps2", c.background.speed_changes.accel_mps2, Range::closed(0.0, 10.0));
  read(bs, "duration_s", c.background.speed_changes.duration_s, Range::positive());
  bs.read("min_gap_s", c.background.speed_changes.min_gap_s, Range::non_negative());
  bs.read("brake_probability", c.background.speed_changes.brake_probability, Range::unit());

  auto rp = root.section("av_response");
  rp.read("enabled", c.av_response.enabled);
  rp.read("range_m", c.av_response.range_m, Range::positive());
  load(rp.section("leader"), c.av_response.leader);
  load(rp.section("follower"), c.av_response.follower);
  load(rp.section("neighbour"), c.av_response.neighbour);
  load(rp.section("target_response"), c.av_response.target_response);

  auto sp = root.section("scripted_policy");
  sp.read("lane_change_time_s", c.scripted_policy.lane_change_time_s, Range::closed(0.5, 20.0));
  sp.read("target_speed_factor", c.scripted_policy.target_speed_factor, Range::closed(0.0, 2.0));
  sp.read("speed_gain_1ps", c.scripted_policy.speed_gain_1ps, Range::positive());
  sp.read("heading_gain_1ps", c.scripted_policy.heading_gain_1ps, Range::positive());
  sp.read("lateral_gain_1ps", c.scripted_policy.lateral_gain_1ps, Range::positive());

  vehicle::load(root.section("vehicle"), c.vehicle);
}

}  // namespace iaplan::sim
