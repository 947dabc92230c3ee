# Teacher data generation: HDV–HDV lane-exchange encounters (no AV). The "ego" HDV's actual future stands in
# for the planned AV trajectory in the teacher's samples. Keys not given keep the defaults of
# configs/default.yaml's documentation (every key is listed there with its unit).
seed: 7                                   # [-] run seed

scenario:
  sumocfg: ../sumo_scenarios/highway3/highway_high.sumocfg  # [path] relative to this file
  duration_s: 20.0                        # [s] simulated time per episode

encounter:
  mode: hdv_hdv                           # [-] two SUMO-driven HDVs; the one with id "ego" plays the AV's part
  kind: random                            # [-] swap, merge or random
  merge_probability: 0.5                  # [-]
  start_s_m: [80.0, 120.0]                # [m]
  gap_m: [-20.0, 20.0]                    # [m]
  speed_factor: [0.7, 0.95]               # [-] fraction of the speed limit
  ego_trigger_s: [3.0, 6.0]               # [s]
  target_trigger_s: [3.0, 6.0]            # [s]

driver:
  speed_factor: [0.9, 1.15]               # [-]
  sigma: [0.1, 0.6]                       # [-]
  tau_s: [0.7, 1.8]                       # [s]
  lc_assertive: [0.7, 2.0]                # [-]
  lc_cooperative: [0.3, 1.0]              # [-]
  lane_change_duration_s: [2.5, 5.0]      # [s]

background:
  vehicles: 4                             # [-] some traffic around the pair
  min_spacing_m: 30.0                     # [m]
  clear_zone_m: 25.0                      # [m]
  span_m: 250.0                           # [m]
