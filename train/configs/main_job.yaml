# The main job's training (scripts/run_main.sh) on the split it renders from assets/
# (out/dataset/train_pbr): the `cpu` preset (input 128, ResNet-18, K = 32) with the lighter
# decoder of the LM-O configs and camera xyz divided by the zoom ratio, first 2000 head-phase
# steps of 32 samples (the pose head alone on exact maps of the split's objects at random
# rotations, corrupted as a decoder gets them wrong; about 13 steps/s on two cores), then 200
# end-to-end steps of 8 (about 2.5 steps/s). Override any key with --set, e.g.
# --set head.steps=0 --set train.steps=50 --set train.out=out/train.
data:
  splits: [out/dataset/train_pbr]   # models: out/dataset/models (the split's DATASET/models)
  visib_fract_min: 0.1
model:
  preset: cpu
  decoder_channels: 128
  decoder_conv_pairs: 2
  xyz_input: zoom
  # SITE's z as an offset from the input's visible depth (train/README.md): on this split's
  # held-out targets the head on exact maps went from 27.7 to 59.6 % ADD(-S) 0.1 d with it (2 / 17
  # discordant targets, p 0.0007; on the decoder's maps 4.3 -> 8.5 %), train/RESULTS.md.
  site_z: input_depth
head:
  steps: 2000
  batch_size: 32
  lr: 1.0e-3
  exact_weight: 1
optim:
  name: ranger
  lr: 5.0e-4          # above the paper's 1e-4: a short run from scratch
  warmup_steps: 20
  anneal_point: 0.72
train:
  steps: 200
  batch_size: 8
  seed: 1
  threads: 2
  loader_threads: 2
  prefetch: 4
  checkpoint_every: 50
  log_every: 5
  out: out/train/main_job
