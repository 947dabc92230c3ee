# Training of the shipped teacher and its no-plan ablation (models/README.md): the predictor: and training:
# sections only; every other key keeps its default. `iaplan train --config configs/teacher_training.yaml`.
predictor:
  step_offset: current_velocity  # [-] the decoder predicts deviations from the target's current-velocity step
training:
  epochs: 30                     # [-] maximum epochs (early stopping after 8 without a better validation ADE)
  threads: 1                     # [-] one torch thread: the run is deterministic for its seed
  student_init: teacher_decoder  # [-] the student starts from the teacher's gate and decoder (our deviation from Algorithm 1: a plan-sensitive student, docs/predictor.md); the baselines ignore it
