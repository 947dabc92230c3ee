# HDV-HDV data of the forced merge (issue 20): the encounter of configs/merge.yaml with a SUMO-driven HDV "ego" in
# the lane that ends, in the AV's place, merging into the platoon of 4 to 8 HDVs in the target lane; the target is
# the platoon HDV beside or just behind it, and answers its own leader in the platoon and the ego at once (yield,
# contest or neither, encounter.target_response). The scene encoder's dense-traffic comparison with the pairwise
# model: docs/results.md, "The merge's HDV-HDV data, with and without a reaction time". The scenario, encounter,
# driver and background sections are configs/merge.yaml's (mode: hdv_hdv aside); keys not given keep the defaults
# of configs/default.yaml's documentation.
seed: 1                                   # [-] run seed

scenario:
  sumocfg: ../sumo_scenarios/merge/merge_high.sumocfg  # [path] relative to this file
  route_id: main                          # [-] route the vehicles drive (first route if absent)
  duration_s: 20.0                        # [s] simulated time per episode
  step_length_s: 0.1                      # [s] SUMO step
  fcd_output: false                       # [-] also write SUMO FCD output to OUT/fcd/

encounter:
  mode: hdv_hdv                           # [-] the ego is a SUMO-driven HDV (configs/merge.yaml: av_hdv)
  kind: lane_end                          # [-] swap, merge, random or lane_end (a forced merge)
  lane_end:                               # kind lane_end
    distance_m: [100.0, 250.0]            # [m] from the AV's start to the end of its lane
    platoon_vehicles: [4.0, 8.0]          # [-] HDVs in the target lane besides the target (half ahead of it)
    time_gap_s: [1.0, 3.0]                # [s] time gap of each platoon HDV to the one ahead
  merge_probability: 0.5                  # [-] chance of a merge when kind is random
  start_s_m: [80.0, 120.0]                # [m] ego's initial arc length along the route
  gap_m: [-15.0, 5.0]                     # [m] target's initial arc length minus the ego's (lane_end: beside or just behind)
  speed_factor: [0.75, 0.95]              # [-] initial speeds as a fraction of the lane speed limit
  ego_trigger_s: [0.5, 1.5]               # [s] when the ego wants to change lanes
  target_trigger_s: [3.0, 5.0]            # [s] when the target HDV is told to change lanes
  lane_change_request_s: 10.0             # [s] how long SUMO holds the target's lane-change request
  ego_lane_change_probability: 1.0        # [-] the ego's first decision is a lane change
  follow_probability: 0.0                 # [-] share of "follow" encounters (teacher data only)
  follow_cut_out_probability: 1.0         # [-] follow: the ego's first decision leaves the target's lane
  cut_in_probability: 0.0                 # [-] share of "cut-in" encounters among the non-follow ones (teacher data)
  cut_in_gap_m: [2.0, 25.0]               # [m] cut-in: gap from the target's front to the ego's rear
  cut_in_speed_ratio: [0.95, 1.1]         # [-] cut-in: the target's initial speed over the ego's
  target_starts_at_desired_speed: false   # [-] the target starts at its own desired speed (cut-in: the ego at its speed / ratio)
  ego_actions:                            # later decisions of the ego (none in the experiment: one lane change)
    rate_per_s: 0.0                       # [1/s]
  target_response:                        # the target's answer to a cut-in by an HDV ego (hdv_hdv mode)
    yield_probability: 0.35               # [-]
    contest_probability: 0.25             # [-]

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

