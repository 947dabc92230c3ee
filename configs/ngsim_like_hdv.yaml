# Teacher data that imitates the NGSIM US-101 subset (docs/results_real_data.md, "Domain gap"): HDV–HDV
# encounters (car following, cut-ins, lane exchanges) on a 5-lane road with the data's lane width, in dense,
# slow traffic. The measured targets: speeds 2.3 / 10.9 / 18.5 m/s (5th / 50th / 95th percentile), space
# headway to the leader 9.5 / 18.9 / 43.7 m, time headway 1.0 / 2.0 / 5.1 s, lane width 3.44 m (median spacing
# of the lane centres). What this config reaches (scripts/domain_gap.py): speeds 7.2 / 11.2 / 16.6 m/s,
# headway 17.6 / 35.4 / 95.9 m: SUMO refuses to insert background vehicles closer than its safe gap, so about
# 15 of the 110 fit and the headways stay about twice the data's. Keys not given keep the defaults documented
# in configs/default.yaml.
seed: 11                                  # [-] run seed

scenario:
  sumocfg: ../sumo_scenarios/us101like/us101like.sumocfg  # [path] 5 lanes x 3.45 m, 29.06 m/s limit
  duration_s: 20.0                        # [s] simulated time per episode

encounter:
  mode: hdv_hdv                           # [-] two SUMO-driven HDVs; the one with id "ego" plays the AV's part
  kind: random                            # [-] swap, merge or random
  merge_probability: 0.5                  # [-]
  start_s_m: [150.0, 250.0]               # [m] inside the background traffic
  gap_m: [-25.0, 25.0]                    # [m]
  speed_factor: [0.1, 0.4]                # [-] initial speeds 2.9 ... 11.6 m/s
  ego_trigger_s: [3.0, 8.0]               # [s]
  target_trigger_s: [3.0, 8.0]            # [s]
  lane_change_request_s: 12.0             # [s]
  # The interactive population of configs/hdv_dataset.yaml (issue 8, docs/scenario.md), which is what the
  # NGSIM pairs mostly are: car following behind the partner (a third of the real windows pair a vehicle
  # with its leader), cut-ins into the target's gap, and swaps/merges. The partner changes its speed at random
  # times (stop-and-go), so the target's future depends on the partner's.
  follow_probability: 0.5                 # [-] share of "follow" encounters (target behind the ego, same lane)
  follow_cut_out_probability: 0.1         # [-] follow: the ego's first decision leaves the lane (else it stays ahead)
  follow_headway_s: [0.2, 0.8]            # [s] follow: the target's headway behind the ego beyond its own tau
  follow_speed_ratio: [0.93, 1.0]         # [-] follow: target's initial speed over the ego's
  cut_in_probability: 0.6                 # [-] share of "cut-in" encounters among the non-follow ones
  cut_in_gap_m: [2.0, 15.0]               # [m] cut-in: gap from the target's front to the ego's rear
  cut_in_speed_ratio: [0.95, 1.1]         # [-] cut-in: the target's initial speed over the ego's
  ego_lane_change_probability: 0.8        # [-] the first decision is a lane change (else the ego keeps its lane)
  ego_actions:                            # later decisions of the ego, at random times (exponential gaps)
    rate_per_s: 0.35                      # [1/s] expected decisions per second
    lane_change_probability: 0.15         # [-] a decision is a lane change (else a speed change)
    accel_mps2: [1.0, 2.5]                # [m/s^2] speed change: acceleration magnitude (either sign)
    duration_s: [1.0, 3.0]                # [s] speed change: how long it is held
    min_gap_s: 1.5                        # [s] at least this long between decisions

driver:
  speed_factor: [0.25, 0.6]               # [-] desired speeds 7.3 ... 17.4 m/s: congested, not free flow
  sigma: [0.3, 0.8]                       # [-] irregular (stop-and-go) driving
  tau_s: [0.7, 1.4]                       # [s] the data's net time gaps ((19 m - 4.6 m) / 11 m/s = 1.3 s)
  accel_mps2: [1.2, 2.5]                  # [m/s^2]
  decel_mps2: [3.0, 4.5]                  # [m/s^2]
  lc_assertive: [0.7, 2.0]                # [-]
  lc_cooperative: [0.3, 1.0]              # [-]
  lane_change_duration_s: [3.0, 6.0]      # [s] slower lateral motion at low speed

background:
  vehicles: 110                           # [-] as dense as SUMO will insert: those that do not fit are dropped
  min_spacing_m: 11.0                     # [m] in one lane at insertion (the data's short headways)
  clear_zone_m: 12.0                      # [m]
  span_m: 80.0                            # [m] traffic concentrated around the pair
