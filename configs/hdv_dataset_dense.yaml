# Teacher data of the scene encoder (issue 20, models/teacher_scene.pt): the HDV-HDV encounter population of
# configs/hdv_dataset.yaml (the same follow / cut-in / swap-merge mix, ego decisions and target responses), in
# denser background traffic, so that the target has neighbours to read: 2.4 per window on average and none in 6 %
# (hdv_dataset.yaml: 0.47 and 60 %). SUMO refuses to insert a vehicle closer than its safe gap, so only 4 (at
# 110 km/h) to 8 (at 60 km/h) of the 30 background vehicles asked for are on the road. Only background: differs from
# hdv_dataset.yaml. Keys not given keep the defaults of configs/default.yaml's documentation.
seed: 7                                   # [-] run seed

scenario:
  sumocfg: ../sumo_scenarios/highway3/highway_high.sumocfg  # [path] relative to this file
  duration_s: 25.0                        # [s] simulated time per episode

encounter:
  mode: hdv_hdv                           # [-] two SUMO-driven HDVs; the one with id "ego" plays the AV's part
  kind: random                            # [-] swap, merge or random
  merge_probability: 0.5                  # [-]
  # The population is chosen so that the target's future depends on what the ego does inside the window's
  # future (issue 8; docs/scenario.md "What makes the encounter interactive", docs/results.md for the
  # measurements): half follow encounters, three in ten cut-ins, two in ten swaps/merges.
  follow_probability: 0.5                 # [-] share of "follow" encounters (target behind the ego, same lane)
  follow_cut_out_probability: 0.1         # [-] follow: the ego's first decision leaves the lane (else it stays ahead)
  follow_headway_s: [0.2, 0.8]            # [s] follow: the target's headway behind the ego beyond its own tau
  follow_speed_ratio: [0.93, 1.0]         # [-] follow: target's initial speed over the ego's
  cut_in_probability: 0.6                 # [-] share of "cut-in" encounters among the non-follow ones
  cut_in_gap_m: [2.0, 20.0]               # [m] cut-in: gap from the target's front to the ego's rear
  cut_in_speed_ratio: [0.95, 1.1]         # [-] cut-in: the target's initial speed over the ego's
  start_s_m: [80.0, 120.0]                # [m]
  gap_m: [-20.0, 20.0]                    # [m]
  speed_factor: [0.7, 0.95]               # [-] fraction of the speed limit
  ego_trigger_s: [3.0, 12.0]              # [s] the ego's first decision, spread over the episode
  target_trigger_s: [3.0, 12.0]           # [s]
  ego_lane_change_probability: 0.8        # [-] the first decision is a lane change (else the ego keeps its lane)
  ego_actions:                            # later decisions of the ego, at random times (exponential gaps)
    rate_per_s: 0.35                      # [1/s] expected decisions per second
    lane_change_probability: 0.15         # [-] a decision is a lane change (else a speed change)
    accel_mps2: [1.0, 3.0]                # [m/s^2] speed change: acceleration magnitude (either sign)
    duration_s: [1.0, 3.0]                # [s] speed change: how long it is held
    min_gap_s: 1.5                        # [s] at least this long between decisions
  target_response:                        # the target's answer to a cut-in by the ego HDV
    yield_probability: 0.35               # [-] opens a gap (SUMO openGap)
    contest_probability: 0.15             # [-] accelerates to close the gap, lcCooperative 0
    range_m: 30.0                         # [m] the ego counts when at most this far ahead
    lateral_speed_mps: 0.25               # [m/s] the ego's lateral speed towards the lane that counts
    reaction_s: [0.3, 1.0]                # [s]
    duration_s: [2.0, 4.0]                # [s]
    yield_headway_s: [2.0, 3.0]           # [s] time headway the yielding HDV opens
    contest_accel_mps2: [1.0, 2.5]        # [m/s^2]
    contest_tau_factor: 0.7               # [-] headway factor while contesting

driver:
  speed_factor: [0.9, 1.15]               # [-]
  sigma: [0.0, 0.3]                       # [-] Krauss dawdling: noise no predictor can explain
  tau_s: [0.7, 1.8]                       # [s]
  lc_assertive: [0.7, 2.0]                # [-]
  lc_cooperative: [0.3, 1.0]              # [-]
  lane_change_duration_s: [2.5, 5.0]      # [s]

background:
  vehicles: 30                            # [-] dense traffic around the pair (SUMO drops those it cannot insert)
  min_spacing_m: 12.0                     # [m] in one lane at insertion
  clear_zone_m: 8.0                       # [m] around the ego's and the target's start
  span_m: 100.0                           # [m] background placed within this distance of the ego's start
