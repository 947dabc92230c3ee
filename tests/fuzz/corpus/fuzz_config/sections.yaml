seed: 3
scenario:
  sumocfg: a.sumocfg
  duration_s: 5
encounter:
  mode: hdv_hdv
  gap_m: [-10, 10]
planner:
  lane_change_times_s: [4.0, 5.0]
predictor:
  model_dim: 8
  attention_heads: 2
training:
  epochs: 3
