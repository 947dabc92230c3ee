# HDV-HDV data of the forced merge in stop-and-go traffic (issue 20): configs/hdv_dataset_merge_eidm.yaml (EIDM
# drivers reacting in 0.7-1.5 s) with a denser platoon (8-12 HDVs at 0.8-1.6 s instead of 4-8 at 1-3 s), 16
# background HDVs in every lane within 300 m of the ego, and random speed changes of all of them
# (background.speed_changes: 0.15 per second per HDV, 60 % of them braking, at 1.5-3.5 m/s^2 for 1-3 s;
# docs/scenario.md, "Speed changes of the HDVs"). The disturbances travel upstream from one follower to the next,
# so the target's future follows its leader's, which the pairwise model cannot see. The ego and the target make no
# such changes. The scene encoder's comparison with the pairwise model: docs/results.md, "The merge in stop-and-go
# traffic".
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
    platoon_vehicles: [8.0, 12.0]         # [-] HDVs in the target lane besides the target (half ahead of it)
    time_gap_s: [0.8, 1.6]                # [s] time gap of each platoon HDV to the one ahead (merge.yaml: 1-3)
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
  car_following_model: EIDM               # [-] SUMO's extended IDM (hdv_dataset_merge.yaml: Krauss)
  reaction_s: [0.7, 1.5]                  # [s] each HDV's reaction time (EIDM treaction; SUMO's default 0.5)

background:
  vehicles: 16                            # [-] background HDVs per episode, in every lane (SUMO refuses some)
  min_spacing_m: 25.0                     # [m] between vehicles in one lane at insertion
  clear_zone_m: 30.0                      # [m] kept free around ego and target at insertion
  span_m: 300.0                           # [m] background placed within ±span of the ego
  speed_changes:                          # every HDV but the ego and the target (here: the platoon)
    rate_per_s: 0.15                      # [1/s] expected changes per second per HDV (default 0: none)
    accel_mps2: [1.5, 3.5]                # [m/s^2] magnitude of the held acceleration
    duration_s: [1.0, 3.0]                # [s] how long it is held
    min_gap_s: 1.5                        # [s] at least this long between two changes of one HDV
    brake_probability: 0.6                # [-] share of braking changes (the others accelerate)
