#pragma once
// The SUMO side of one episode (private to sim/): the session, our vehicle types and the inserted vehicles,
// reading every vehicle through the frame adapter, lane-change requests, the AV response profile's parameter
// changes, pushing the AV's pose, and stepping. Nothing outside this file and road_network.cpp calls libsumo
// during an episode.

#include "iaplan/common/episode_log.hpp"
#include "iaplan/common/road.hpp"
#include "iaplan/sim/episode.hpp"
#include "iaplan/sim/policy.hpp"
#include "sim/sumo_session.hpp"

#include <deque>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace iaplan::sim {

/// Who drives the ego vehicle.
enum class EgoDriver {
  kSumoHdv,  ///< hdv_hdv: an HDV driven by SUMO
  kPlantAv,  ///< the AV, moved by our plant (the policy's commands)
  kSumoAv,   ///< the AV, driven by SUMO's own models (the sumo_driver reference)
};

/// The ego driver a config asks for.
EgoDriver ego_driver(const SimConfig& config);

/// How the AV stands to an HDV for the response profile (DESIGN.md §4).
enum class AvRelation { kNone, kLeader, kFollower, kNeighbour };

/// A vehicle of the episode as we track it.
struct TrackedVehicle {
  std::string id;
  Role role = Role::kHdv;
  double length_m = 4.5;
  double width_m = 1.8;
  EpisodeSpec::Driver driver;
  double base_min_gap_m = 2.5;
  AvRelation relation = AvRelation::kNone;
  bool contesting = false;        ///< answering a cut-in by contesting the gap (TargetResponseConfig)
  std::deque<RoadState> history;  ///< road-frame states at every step, newest last (3 s)
};

/// Every tracked vehicle at one instant, by id (the ids' order is the log's row order).
struct Snapshot {
  double time_s = 0.0;
  std::map<std::string, OtherVehicle> vehicles;
  const OtherVehicle& ego() const { return vehicles.at(kEgoId); }
  const OtherVehicle& target() const { return vehicles.at(kTargetId); }
};

/// The AV after a step, for the road-departure check (leaving the road is an outcome, DESIGN.md §14).
struct AvRoadCheck {
  bool on_road = true;         ///< the plant's centre lies on a lane of the road geometry
  bool mapped_by_sumo = true;  ///< SUMO placed the AV on a lane of its network
  Frenet frenet;               ///< the plant's centre in the road frame
  double pose_error_m = 0.0;   ///< SUMO's reported centre vs the plant's (0 when not mapped)
};

class SumoWorld {
 public:
  /// Loads SUMO for the episode and inserts its vehicles (one simulation step, so that SUMO has placed
  /// them). Throws std::runtime_error if SUMO cannot load or cannot insert the ego or the target.
  SumoWorld(const SimConfig& config, const EpisodeSpec& spec, const RoadGeometry& road, EgoDriver ego,
            const std::string& fcd_path);

  /// True while both encounter vehicles are in the simulation (neither has reached the route's end).
  bool encounter_present() const;
  bool present(const std::string& id) const;
  double time_s() const;
  /// The AV's plant state where SUMO inserted it (av_hdv mode).
  vehicle::State inserted_av_state() const;

  /// Reads every tracked vehicle and appends its road-frame state to its history. A plant-driven AV is
  /// taken from `av` (the plant state) and `av_accel_mps2` instead of SUMO.
  Snapshot observe(const vehicle::State& av, double av_accel_mps2);

  /// SUMO's collision records of the last step as (collider, victim) pairs.
  std::vector<std::pair<std::string, std::string>> sumo_collisions() const;
  /// A TraCI lane-change request (SUMO executes it when it judges it safe).
  void request_lane_change(const std::string& id, int lane, double duration_s);
  /// Applies the response profile's parameter change for `relation` (no-op when it did not change).
  void set_relation(const std::string& id, AvRelation relation);
  /// Starts or ends contesting a gap: lcCooperative 0 and the headway multiplied by `tau_factor`, on top of
  /// the response profile's change.
  void set_contesting(const std::string& id, bool contesting, double tau_factor);
  /// SUMO holds the acceleration for the duration (within its safe speed).
  void hold_acceleration(const std::string& id, double accel_mps2, double duration_s);
  /// SUMO's openGap: `id` opens a time headway to `reference` over the duration.
  void open_gap(const std::string& id, const std::string& reference, double headway_s, double duration_s);
  /// Ends `id`'s gap control (SUMO counts an open_gap's duration only once the gap is reached, which never
  /// happens when the reference has fallen behind).
  void close_gap(const std::string& id);
  /// Pushes the AV pose for the next step (SUMO applies a move one step later, DESIGN.md §4).
  void push_av(const vehicle::State& av);
  void step();
  /// After a step: where the plant's AV is relative to the road (its centre on a lane of the road geometry,
  /// and whether SUMO placed it on a lane), and SUMO's reported centre against the plant's.
  AvRoadCheck check_av_on_road(const vehicle::State& av) const;

  std::map<std::string, TrackedVehicle>& vehicles() { return tracked_; }
  const TrackedVehicle& vehicle(const std::string& id) const { return tracked_.at(id); }

 private:
  void insert_vehicles();
  void check_inserted();
  void apply_parameters(TrackedVehicle& v);

  const SimConfig& config_;
  const EpisodeSpec& spec_;
  const RoadGeometry& road_;
  EgoDriver ego_;
  double contest_tau_factor_ = 1.0;
  /// EIDM: the additional file of the HDVs' vehicle types (one each, with its reaction time) that SUMO loads
  /// with the episode; removed once the session is up. Empty with Krauss.
  struct TypeFile {
    std::string path;
    TypeFile() = default;
    explicit TypeFile(std::string p) : path(std::move(p)) {}
    TypeFile(const TypeFile&) = delete;
    TypeFile& operator=(const TypeFile&) = delete;
    ~TypeFile() { remove(); }
    void remove();
  };
  TypeFile hdv_types_;
  SumoSession session_;
  std::string route_;
  /// The network has a junction whose internal lanes are shorter than kShortJunction_m (push_av).
  bool short_junctions_ = false;
  std::map<std::string, TrackedVehicle> tracked_;
};

}  // namespace iaplan::sim
