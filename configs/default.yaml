# iaplan default configuration: the default experiment. AV–HDV lane-exchange encounters on the 3-lane highway
# at 60 and 110 km/h, the AV driven by the predictor–TOPSIS–MPC pipeline with the shipped student, paired with
# and without the uncertainty constraint (iaplan experiment). `simulate`/`generate` run the same encounters.
# Units in the trailing comment of every key. Intervals [min, max] are sampled uniformly per episode.
seed: 1                                   # [-] run seed; episode seeds derive from (seed, episode index)
policy: pipeline                          # [-] who drives the AV: pipeline, scripted or sumo_driver

experiment:                               # iaplan experiment
  variants: [with_uncertainty, without_uncertainty]  # [-] built-in: cv_predictor, no_plan_input, sumo_driver, ...
  reference_variant: with_uncertainty     # [-] paired differences are taken against it
  scenarios:                              # [path] speed class: scenario; episode i runs on the (i mod n)-th
    low: ../sumo_scenarios/highway3/highway_low.sumocfg
    high: ../sumo_scenarios/highway3/highway_high.sumocfg
  bootstrap_resamples: 2000               # [-] resamples of the bootstrap intervals
  bootstrap_seed: 1                       # [-]

pipeline:                                 # the AV policy (predictor, planner, MPC)
  predictor: student                      # [-] entry of predictors for the HDVs within the interaction range: the student (transferred to AV-HDV data, paper III-B)
  replan_period_s: 0.2                    # [s] planning cycle (the MPC runs every 0.1 s step)
  interaction_range_m: 60.0               # [m] HDVs within this arc-length distance get the learned predictor
  perception_range_m: 150.0               # [m] HDVs farther away are ignored; between the two: constant velocity
  desired_speed_factor: 1.0               # [-] desired speed / the AV's initial speed (capped by the limit)
  min_manoeuvre_time_s: 1.5               # [s] a replanned lane change keeps its end time, at least this long
  plan_latency_steps: 0                   # [steps] modelled computation delay: a plan takes effect this many 0.1 s steps after its observation
  log_predictions: nearest                # [-] predictions logged per cycle (chosen plan): nearest HDV, or every interactive one (closed-loop calibration)

predictors:                               # model files and their calibrations (iaplan calibrate); cv is built in
  teacher:
    model: ../models/teacher.pt           # [path] relative to this file
    calibration: ../models/closed_loop/default/teacher.calibration.json  # [path] fitted on this config's own closed loop, per road speed class (calibrate_closed_loop.sh --speed-limit-edges 25)
  no_plan:                                # the non-interactive ablation (variant no_plan_input)
    model: ../models/no_plan.pt           # [path]
    calibration: ../models/closed_loop/default/no_plan.calibration.json  # [path] fitted on this config's own closed loop, per road speed class (calibrate_closed_loop.sh --speed-limit-edges 25)
  cv:
    calibration: ../models/closed_loop/default/cv.calibration.json  # [path] fitted on this config's own closed loop, per road speed class (calibrate_closed_loop.sh --speed-limit-edges 25)
  student:                                # hint + bounded distillation on closed-loop AV-HDV data, started from the teacher's gate and decoder (variant student)
    model: ../models/student.pt           # [path]
    calibration: ../models/closed_loop/default/student.calibration.json  # [path] fitted on this config's own closed loop, per road speed class (calibrate_closed_loop.sh --speed-limit-edges 25)
  finetune:                               # the teacher fine-tuned on the same AV-HDV data (variant finetune)
    model: ../models/finetune.pt          # [path]
    calibration: ../models/closed_loop/default/finetune.calibration.json  # [path] fitted on this config's own closed loop, per road speed class (calibrate_closed_loop.sh --speed-limit-edges 25)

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
  car_following_model: Krauss             # [-] SUMO's car-following model of every HDV: Krauss (reacts to the leader's present state) or EIDM (the extended IDM: acts at action points up to 0.5 s apart, estimates gap and speed with errors; ignores sigma)

background:
  vehicles: 0                             # [-] background HDVs per episode
  min_spacing_m: 25.0                     # [m] between vehicles in one lane at insertion
  clear_zone_m: 30.0                      # [m] kept free around ego and target at insertion
  span_m: 300.0                           # [m] background placed within ±span of the ego
  speed_changes:                          # random braking/acceleration of every HDV but the ego and the target
    rate_per_s: 0.0                       # [1/s] expected changes per second per HDV (0: none; hdv_dataset_merge_stopgo.yaml: 0.15)
    accel_mps2: [1.0, 3.0]                # [m/s^2] magnitude of the held acceleration (SUMO keeps the safe speed)
    duration_s: [1.0, 3.0]                # [s] how long it is held
    min_gap_s: 1.5                        # [s] at least this long between two changes of one HDV
    brake_probability: 0.5                # [-] share of braking changes (the others accelerate)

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
  target_response:                        # the target's answer to the AV cutting in ahead of it (docs/scenario.md)
    yield_probability: 0.25               # [-] opens a gap (SUMO openGap)
    contest_probability: 0.4              # [-] contests the gap: accelerates, lcCooperative 0, shorter headway
    range_m: 30.0                         # [m] the AV counts when at most this far ahead
    lateral_speed_mps: 0.25               # [m/s] the AV's lateral speed towards the lane that counts
    reaction_s: [0.3, 1.0]                # [s]
    duration_s: [2.0, 4.0]                # [s]
    yield_headway_s: [2.0, 3.0]           # [s]
    contest_accel_mps2: [1.0, 2.5]        # [m/s^2]
    contest_tau_factor: 0.7               # [-]

metrics:                                  # episode metrics of the experiments (docs/experiments.md)
  in_lane_lateral_speed_mps: 0.5          # [m/s] at-fault rule: rear-ended in its lane below this lateral speed
  ttc_cap_s: 100.0                        # [s] TTC reported when nothing closes in

scripted_policy:                          # the AV policy shipped with the driver
  lane_change_time_s: 4.5                 # [s] quintic lane-change duration
  target_speed_factor: 1.0                # [-] cruise speed / initial speed
  speed_gain_1ps: 0.8                     # [1/s] speed feedback
  heading_gain_1ps: 2.5                   # [1/s] heading feedback
  lateral_gain_1ps: 0.6                   # [1/s] lateral-offset feedback

vehicle:                                  # the AV (paper Table I) and its actuator limits
  mass_kg: 1274.0                         # [kg]
  yaw_inertia_kgm2: 606.1                 # [kg m^2]
  cornering_front_npr: 85000.0            # [N/rad] per tyre (axle force 2 c alpha)
  cornering_rear_npr: 112000.0            # [N/rad] per tyre
  cg_to_front_m: 1.016                    # [m]
  cg_to_rear_m: 1.562                     # [m]
  friction_mu: 0.85                       # [-]
  length_m: 4.5                           # [m]
  width_m: 1.8                            # [m]
  max_steer_rad: 0.5                      # [rad] |delta| bound (Eq. 19c)
  min_accel_mps2: -6.0                    # [m/s^2] a_x lower bound (Eq. 19b)
  max_accel_mps2: 3.0                     # [m/s^2] a_x upper bound (Eq. 19b)
  kinematic_blend_low_mps: 0.5            # [m/s] plant purely kinematic below this speed
  kinematic_blend_high_mps: 1.5           # [m/s] plant purely dynamic above this speed

mpc:                                      # trajectory-tracking MPC (paper Eq. 19)
  horizon_steps: 20                       # [-] N_p
  step_s: 0.1                             # [s] prediction step
  weight_vx: 30.0                         # [1/(m/s)^2] Q1
  weight_x: 300.0                         # [1/m^2] Q2
  weight_y: 300.0                         # [1/m^2] Q3
  weight_ax: 0.5                          # [1/(m/s^2)^2] R1
  weight_steer: 0.1                       # [1/rad^2] R2
  slack_weight_linear: 10000.0            # [1/rad] linear penalty of soft-constraint slacks
  slack_weight_quadratic: 100000.0        # [1/rad^2] quadratic penalty of soft-constraint slacks
  solver: dense                           # [-] QP backend: dense (interior point on Eigen) or ipopt
  real_time: false                        # [-] true: also stop each solve at deadline_s of wall clock (results then depend on the machine)
  deadline_s: 0.02                        # [s] wall-clock budget per solve in the real-time mode, then fallback
  max_iterations: 60                      # [-] iteration budget per solve (the only budget outside the real-time mode)
  tolerance: 1.0e-6                       # [-] convergence tolerance (Ipopt tol; dense: relative duality gap)
  warm_start: true                        # [-] start from the shifted previous solution
  screening_fraction: 0.5                 # [-] soft constraints enter the QP above this fraction of their bound
  screening_max_rounds: 4                 # [-] ipopt: re-solves adding violated left-out constraints (dense: until none)
  fallback_decel_mps2: 6.0                # [m/s^2] MPC braking fallback deceleration (= planner.braking_decel_mps2)
  linearization: reference                # [-] stage k about the reference at k*step_s (reference) or all about the current state (current)

planner:                                  # candidate planner (paper Section IV-A/B)
  lane_change_times_s: [4.5]              # [s] lateral manoeuvre durations
  target_speed_offsets_mps: [-4.0, -2.0, 0.0, 2.0, 4.0]  # [m/s] target speeds relative to the current speed
  start_delays_s: [0.0, 1.0]              # [s] lane-change start delays
  max_accel_mps2: 2.0                     # [m/s^2] a_x,max of the speed profiles
  max_jerk_mps3: 2.0                      # [m/s^3] G_max of the speed profiles
  braking_decel_mps2: 6.0                 # [m/s^2] braking fallback (the AV's actuator limit: HDVs brake at up to 5.5)
  braking_jerk_mps3: 8.0                  # [m/s^3] braking fallback
  braking_lateral_share: 0.7              # [-] braking's lateral motion ends within this share of the time to the stop
  braking_min_lateral_s: 1.0              # [s] ... and takes at least this long
  braking_quick_lateral_share: 0.5        # [-] each lane's braking also as a quick return, its lateral motion in this share of the regular one's (0 = off, the paper; docs/planning_control.md)
  braking_quick_min_lateral_s: 1.5        # [s] ... taking at least this long (1 s while braking at 6 m/s^2 left the AV turned off the road's direction)
  braking_switch_margin_m: 1.0            # [m] more clearance another lane's braking needs to replace the incumbent's
  braking_max_escape_heading_rad: 0.1     # [rad] largest heading against the road of braking into another lane
  braking_escape_follower_decel_mps2: 4.0  # [m/s^2] braking into another lane leaves each HDV behind there its stopping distance at this deceleration (RSS; 0 = off, the paper; docs/roads.md)
  braking_escape_reaction_s: 1.0         # [s] ... after this reaction time
  lateral_start_speed_mps: 1.0            # [m/s] below it a candidate's lateral motion waits until its speed reaches it (a car cannot move sideways at a standstill; 0 = paper)
  reference_step_s: 0.1                   # [s] MPC reference sampling (divides 0.2 s)
  side_slip_coefficient: 0.02             # [s^2/m] c in |beta| <= atan(c mu g) (Eq. 9)
  safe_distance_m: 1.0                    # [m] S_saf, clearance between the vehicle boxes
  use_uncertainty: true                   # [-] false: L_ell = 0, O_saf against the predicted centre
  region_horizon_s: 5.0                   # [s] the regions enter the distance constraint up to this time, later the mean prediction with S_saf (5.0 = the paper's whole horizon)
  zeta_longitudinal_1pm2: 0.01            # [1/m^2] zeta_1 of O_saf
  zeta_lateral_1pm2: 0.5                  # [1/m^2] zeta_2 of O_saf
  weight_safety: 0.4                      # [-] TOPSIS weight of O_saf
  weight_stability: 0.2                   # [-] TOPSIS weight of O_sta
  weight_comfort: 0.2                     # [-] TOPSIS weight of O_com
  weight_efficiency: 0.2                  # [-] TOPSIS weight of O_eff (ours; 0 = paper; closed loop needs it, docs/experiments.md)
  safety_negligible: 1.0e-4               # [-] O_saf below this ranks as 0 (0 = paper)
  lane_change_priority: true              # [-] rank feasible lane changes first (false: one ranking, the paper's)

tune_mpc:                                 # `iaplan tune-mpc`: NLopt search of Q, R
  speeds_mps: [20.0, 30.0]                # [m/s] one reference lane change per speed
  lane_change_offset_m: 3.5               # [m] H
  lane_change_time_s: 4.5                 # [s] T
  start_time_s: 1.0                       # [s] lane change starts
  duration_s: 8.0                         # [s] simulated time per run
  effort_accel_weight: 0.01               # [m^2/(m/s^2)^2] objective weight of mean a_x^2
  effort_steer_rate_weight: 1.0           # [m^2/(rad/s)^2] objective weight of mean (d delta/dt)^2
  fallback_penalty: 10.0                  # [m^2] objective added per fallback step
  algorithm: bobyqa                       # [-] bobyqa or neldermead
  max_evaluations: 40                     # [-] closed-loop trials
  log10_range: 1.5                        # [-] search +- this around the starting log10-weights

# Predictor architecture (stored in every model file) and training schedule (`iaplan train`).
predictor:
  model_dim: 32          # [-] width of every encoder feature (history, road, V2V and V2R tokens)
  attention_heads: 2     # [-] heads of every multi-head attention; must divide model_dim
  feedforward_dim: 64    # [-] hidden width of the encoder feed-forward blocks
  decoder_hidden: 64     # [-] GRU cell hidden size; h0 (6 x model_dim) is projected to it
  head_hidden: 64        # [-] hidden width of the ReLU head that maps a GRU state to a step dX
  gate_hidden: 32        # [-] hidden width of the sigmoid gate network giving eps in [0, 1]
  dropout: 0.1           # [-] dropout probability in the encoders, training only, in [0, 1)
  decoder_input: concat  # [-] GRU input: concat = [eps*X_AV, X_HDV] (default); sum = eps*X_AV + X_HDV (Eq. 2)
  plan_input: true       # [bool] false: non-interactive ablation, AV plan input zeroed (same as --no-plan-input)
training:
  epochs: 60                    # [-] maximum number of epochs (--epochs overrides)
  batch_size: 64                # [samples] per Adam step
  learning_rate: 0.001          # [-] Adam initial learning rate
  lr_decay_per_epoch: 0.96      # [-] learning rate multiplied by this after every epoch, in (0, 1]
  weight_decay: 0.0             # [-] Adam L2 penalty
  grad_clip_norm: 5.0           # [-] gradient-norm clip, 0 = off
  early_stopping_patience: 8    # [epochs] stop after this many epochs without a better validation ADE
  validation_fraction: 0.2      # [-] share of episodes held out for validation (teacher: 80/20 by episode)
  student_validation_fraction: 0.1  # [-] the same for the student stages hint and distill (90/10 by episode)
  distill_weight: 0.4           # [-] nu of Eq. (4): weight of the bounded teacher loss L_T
  distill_margin_m2: 0.0        # [m^2] n of Eq. (3), compared with per-sample mean squared errors
  whatif_weight: 0.0            # [-] what-if distillation (not in the paper; 0: off): teacher answers to perturbed plans
  whatif_accel_mps2: 2.0        # [m/s^2] what-if plans: speed change of up to this, held over the horizon
  whatif_lateral_m: 3.5         # [m] what-if plans: lane change of this size (in 2 of 3 plans)
  student_init: teacher_decoder # [-] student start weights: teacher_decoder = the teacher's gate and decoder (ours; plan-sensitive student, docs/predictor.md), random = Algorithm 1, teacher = all; the baselines ignore it
  gate_weight: 0.0              # [-] gate regularisation (not in the paper; 0: off): distillation adds this x mean (eps_S - eps_T)^2
  branch_data: []               # [path] counterfactual branch runs (iaplan counterfactual --out) added to the student's training split (not in the paper)
  branch_difference_weight: 0.0 # [-] what-if difference loss on branch_data (not in the paper; 0: off): each step adds this x SmoothL1 of the predicted vs SUMO's responses to one scene's plans, each minus the scene's mean
  branch_difference_scenes: 8   # [-] branch scenes drawn per optimiser step for that loss
  threads: 1                    # [-] torch + BLAS intra-op threads; 1 for a deterministic run (--threads)
