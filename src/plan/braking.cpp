#include "braking.hpp"

#include "candidate.hpp"

#include <algorithm>
#include <cmath>

namespace iaplan::plan::detail {

namespace {

// The largest angle between the direction of travel and the road over a candidate's lateral motion.
double largest_heading_rad(const Candidate& c) {
  double worst = 0.0;
  for (double t = 0.0; t <= c.start_delay_s + c.lateral_time_s + 1e-9; t += 0.1) {
    const CandidateState st = sample(c, t);
    worst = std::max(worst, std::atan2(std::abs(st.vd_mps), std::max(st.vs_mps, 0.5)));
  }
  return worst;
}

}  // namespace

std::vector<Candidate> braking_candidates(const PlannerInput& in, const PlannerConfig& cfg,
                                          const std::function<double(double)>& lateral_time_s) {
  // The lateral motion ends before the stop: a car cannot move sideways at a standstill, and a lateral
  // profile that outlasts the stop keeps the reference drifting the way the AV is already moving while its
  // speed falls (docs/results.md, the road departure of episode 87).
  const double stop_s =
      SpeedProfile(std::max(0.0, in.av.vs_mps), in.av_accel_s_mps2, 0.0, cfg.braking_decel_mps2, cfg.braking_jerk_mps3)
          .settle_time_s();
  const double stop_limit_s = std::max(cfg.braking_min_lateral_s, cfg.braking_lateral_share * stop_s);
  std::vector<double> lanes = {in.current_lane_centre_d_m};
  for (const auto* list : {&in.target_lane_centres_d_m, &in.escape_lane_centres_d_m}) {
    for (double target : *list) {
      if (std::none_of(lanes.begin(), lanes.end(), [target](double d) { return std::abs(d - target) < 1e-6; })) {
        lanes.push_back(target);
      }
    }
  }
  std::vector<Candidate> out;
  out.reserve(lanes.size());
  for (double target : lanes) {
    out.push_back(make_candidate(CandidateKind::kBraking, in, target, 0.0, 0.0,
                                 std::min(lateral_time_s(target), stop_limit_s), cfg.braking_decel_mps2,
                                 cfg.braking_jerk_mps3));
  }
  if (cfg.braking_quick_lateral_share <= 0.0) {
    return out;
  }
  const bool at_rest = at_rest_laterally(in);
  for (double target : lanes) {
    const double regular_s = std::min(lateral_time_s(target), stop_limit_s);
    const double quick_s = std::max(cfg.braking_quick_min_lateral_s, cfg.braking_quick_lateral_share * regular_s);
    if (quick_s < regular_s - 1e-6 && !(at_rest && std::abs(target - in.av.d_m) < kAtRestLateral)) {
      out.push_back(make_candidate(CandidateKind::kBraking, in, target, 0.0, 0.0, quick_s, cfg.braking_decel_mps2,
                                   cfg.braking_jerk_mps3));
    }
  }
  return out;
}

bool cuts_in_front_of_a_follower(const Candidate& c, const PlannerInput& in, const PlannerConfig& cfg,
                                 double av_length_m) {
  const double lane_offset_m = c.target_d_m - in.current_lane_centre_d_m;
  if (cfg.braking_escape_follower_decel_mps2 <= 0.0 || std::abs(lane_offset_m) < 1e-6) {
    return false;
  }
  const double v_av = std::max(0.0, in.av.vs_mps);
  for (const HdvInput& h : in.hdvs) {
    const RoadState& now = h.scene.hdv_history[kHistoryPoints - 1];
    // In the lane the braking goes to (nearer its centre than the AV's lane's), and not ahead of the AV.
    if (std::abs(now.d_m - c.target_d_m) >= 0.5 * std::abs(lane_offset_m) || now.s_m > in.av.s_m) {
      continue;
    }
    const double gap_m = in.av.s_m - now.s_m - 0.5 * (av_length_m + h.length_m);
    const double v_r = std::max(0.0, now.vs_mps);
    const double needed_m = v_r * cfg.braking_escape_reaction_s +
                            v_r * v_r / (2.0 * cfg.braking_escape_follower_decel_mps2) -
                            v_av * v_av / (2.0 * cfg.braking_decel_mps2);
    if (gap_m < needed_m) {
      return true;
    }
  }
  return false;
}

int choose_braking(const std::vector<Candidate>& candidates, int first, const PlannerInput& in,
                   const PlannerConfig& cfg, double av_length_m) {
  int incumbent = first;
  if (in.manoeuvre_time_s > 0.0) {
    for (int i = first; i < static_cast<int>(candidates.size()); ++i) {
      if (std::abs(candidates[i].target_d_m - in.manoeuvre_target_d_m) < 1e-6) {
        incumbent = i;  // the regular braking of the manoeuvre's lane (its quick return comes later)
        break;
      }
    }
  }
  // An escape into another lane must stay within the heading limit: at low speed a lane change squeezed
  // into the stopping time is a swerve the MPC cannot arrest in the next lane. The kept manoeuvre's lane is
  // no exception: an abort that has carried the AV across the line would otherwise be finished as such a
  // swerve, and the AV stop yawed to the road, where no candidate passes the side-slip check again (the
  // failed merges at 60 km/h, docs/results.md). It then brakes in the lane it is in.
  const auto swerves = [&](const Candidate& c) {
    return c.rejection == RejectionReason::kSideSlip || largest_heading_rad(c) > cfg.braking_max_escape_heading_rad ||
           cuts_in_front_of_a_follower(c, in, cfg, av_length_m);
  };
  if (incumbent != first && swerves(candidates[incumbent])) {
    incumbent = first;
  }
  // The incumbent's lane (its regular braking and its quick return) counts the switch margin as a bonus.
  const double incumbent_d_m = candidates[incumbent].target_d_m;
  const auto score = [&](const Candidate& c) {
    return c.min_distance_margin_m +
           (std::abs(c.target_d_m - incumbent_d_m) < 1e-6 ? cfg.braking_switch_margin_m : 0.0);
  };
  int best = incumbent;
  double best_score = score(candidates[incumbent]);
  for (int i = first; i < static_cast<int>(candidates.size()); ++i) {
    const Candidate& c = candidates[i];
    if (i == incumbent || swerves(c)) {
      continue;
    }
    // Braking that stays on the road beats braking off it (in a lane that ends before the AV stops).
    const bool stays = !c.leaves_road;
    const bool best_stays = !candidates[best].leaves_road;
    if (stays && !best_stays) {
      best = i;
      best_score = score(c);
      continue;
    }
    if (stays == best_stays && score(c) > best_score) {
      best = i;
      best_score = score(c);
    }
  }
  // When every braking without a swerve leaves the road, a swerve that stays on it is the lesser risk:
  // leaving the road is a crash (merge episode 587, docs/results.md, where the only braking without a swerve
  // stopped in the ending lane's taper). The one with the most room.
  if (candidates[best].leaves_road) {
    for (int i = first; i < static_cast<int>(candidates.size()); ++i) {
      const Candidate& c = candidates[i];
      if (!c.leaves_road &&
          (candidates[best].leaves_road || c.min_distance_margin_m > candidates[best].min_distance_margin_m)) {
        best = i;
      }
    }
  }
  return best;
}

}  // namespace iaplan::plan::detail
