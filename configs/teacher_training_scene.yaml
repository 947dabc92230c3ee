# Training of the scene teacher (issue 20, models/teacher_scene.pt) and of the merge's scene student
# (models/student_merge_scene.pt): configs/teacher_training.yaml with the scene encoder over the target's 8
# neighbour slots, and more regularisation, without which the scene encoder memorises the training episodes'
# surroundings (docs/results.md, "Scene encoder"). `iaplan train --stage teacher --config configs/teacher_training_scene.yaml`.
predictor:
  step_offset: current_velocity  # [-] the decoder predicts deviations from the target's current-velocity step
  neighbours: 8                  # [-] the scene encoder: the AV, the target and up to 8 of its neighbours in the V2V attention
  dropout: 0.3                   # [-] encoder dropout, training only (default 0.1)
training:
  epochs: 30                     # [-] maximum epochs (early stopping after 8 without a better validation ADE)
  threads: 1                     # [-] one torch thread: the run is deterministic for its seed
  weight_decay: 1.0e-4           # [-] Adam weight decay (default 0)
  student_init: teacher_decoder  # [-] the student starts from the teacher's gate and decoder (as configs/teacher_training.yaml); the baselines ignore it
