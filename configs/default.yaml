# iaplan default configuration: one AV–HDV lane-exchange encounter on the high-speed 3-lane highway.
# Units in the trailing comment of every key. Intervals [min, max] are sampled uniformly per episode.
seed: 1                                   # [-] run seed; episode seeds derive from (seed, episode index)

scenario:
  sumocfg: ../sumo_scenarios/highway3/highway_high.sumocfg  # [path] relative to this file
  route_id: main                          # [-] route the vehicles drive (first route if absent)
  duration_s: 20.0                        # [s] simulated time per episode
  step_length_s: 0.1                      # [s] SUMO step
  fcd_output: false                       # [-] also write SUMO FCD output to OUT/fcd/

encounter:
  mode: av_hdv                            # [-] av_hdv (AV + HDV) or hdv_hdv (two HDVs, one labelled ego)
  kind: random                            # [-] swap, merge or random
  merge_probability: 0.5                  # [-] chance of a merge when kind is random
  start_s_m: [80.0, 120.0]                # [m] ego's initial arc length along the route
  gap_m: [-20.0, 20.0]                    # [m] target's initial arc length minus the ego's
  speed_factor: [0.75, 0.95]              # [-] initial speeds as a fraction of the lane speed limit
  ego_trigger_s: [3.0, 5.0]               # [s] when the ego wants to change lanes
  target_trigger_s: [3.0, 5.0]            # [s] when the target HDV is told to change lanes
  lane_change_request_s: 10.0             # [s] how long SUMO holds the target's lane-change request

driver:                                   # per-episode randomisation of the HDVs (Krauss + LC2013)
  speed_factor: [0.95, 1.10]              # [-] desired speed / speed limit
  sigma: [0.1, 0.5]                       # [-] Krauss driver imperfection
  tau_s: [0.8, 1.6]                       # [s] desired time headway
  accel_mps2: [2.0, 3.0]                  # [m/s^2] maximum acceleration
  decel_mps2: [4.0, 5.5]                  # [m/s^2] comfortable deceleration
  lc_assertive: [0.8, 1.5]                # [-] LC2013 lcAssertive
  lc_cooperative: [0.5, 1.0]              # [-] LC2013 lcCooperative
  lane_change_duration_s: [2.5, 4.0]      # [s] SUMO --lanechange.duration for the episode

background:
  vehicles: 0                             # [-] background HDVs per episode
  min_spacing_m: 25.0                     # [m] between vehicles in one lane at insertion
  clear_zone_m: 30.0                      # [m] kept free around ego and target at insertion
  span_m: 300.0                           # [m] background placed within ±span of the ego

av_response:                              # how HDVs respond to the AV (an assumption: docs/scenario.md)
  enabled: true                           # [-]
  range_m: 60.0                           # [m] AV counts as leader/follower/neighbour within this distance
  leader:                                 # AV ahead in the HDV's lane
    tau_factor: 1.4                       # [-] multiplies the HDV's headway
    min_gap_extra_m: 1.5                  # [m] added to the HDV's minimum gap
    lc_assertive_factor: 1.0              # [-]
    lc_cooperative_factor: 1.0            # [-]
  follower:                               # AV behind in the HDV's lane
    tau_factor: 1.0                       # [-]
    min_gap_extra_m: 0.0                  # [m]
    lc_assertive_factor: 1.2              # [-]
    lc_cooperative_factor: 1.0            # [-]
  neighbour:                              # AV in the lane the HDV wants
    tau_factor: 1.0                       # [-]
    min_gap_extra_m: 0.0                  # [m]
    lc_assertive_factor: 0.7              # [-]
    lc_cooperative_factor: 0.6            # [-]

scripted_policy:                          # the AV policy shipped with the driver
  lane_change_time_s: 4.5                 # [s] quintic lane-change duration
  target_speed_factor: 1.0                # [-] cruise speed / initial speed
  speed_gain_1ps: 0.8                     # [1/s] speed feedback
  heading_gain_1ps: 2.5                   # [1/s] heading feedback
  lateral_gain_1ps: 0.6                   # [1/s] lateral-offset feedback

vehicle:                                  # the AV (paper Table I)
  mass_kg: 1274.0                         # [kg]
  yaw_inertia_kgm2: 606.1                 # [kg m^2]
  cornering_front_npr: 85000.0            # [N/rad] per tyre
  cornering_rear_npr: 112000.0            # [N/rad] per tyre
  cg_to_front_m: 1.016                    # [m]
  cg_to_rear_m: 1.562                     # [m]
  friction_mu: 0.85                       # [-]
  length_m: 4.5                           # [m]
  width_m: 1.8                            # [m]
