# Training settings of the sim-to-real comparison on NGSIM (scripts/sim_to_real.sh, docs/results_real_data.md):
# the default architecture (it must match the SUMO teacher's for the hint stage) and a shorter schedule, so
# that every model of three seeds trains in a few minutes on one core. Keys not given keep the defaults of
# configs/default.yaml.
training:
  epochs: 40                   # [-] maximum per phase
  early_stopping_patience: 6   # [-] epochs without a better validation ADE (hint: validation hint loss)
predictor:
  step_offset: current_velocity  # [-] as the SUMO teachers (configs/teacher_training.yaml): deviations from constant velocity
