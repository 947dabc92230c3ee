# Predictor architecture and training schedule (`iaplan train --config FILE`). Every key is optional; the
# values shown are the defaults. The architecture is stored in each model file.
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
  threads: 1                    # [-] torch + BLAS intra-op threads; 1 for a deterministic run (--threads)
