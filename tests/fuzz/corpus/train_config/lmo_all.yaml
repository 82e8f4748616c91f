# Issue 7's all-objects run: one model for the 8 LM-O objects (1 5 6 8 9 10 11 12), `cpu`
# preset, from scratch on scenes of scenes/lmo_pbr.yaml (scripts/accuracy_lmo.sh renders them
# into out/lmo/train_pbr), tested on scenes/lmo_pbr_test.yaml (another seed, unseen textures).
# Same per-step cost as lmo_driller.yaml; eight objects share the steps. Measured so far: 800
# steps with one thread beside another run (scripts/accuracy_lmo.sh all with THREADS=1).
# The script logs the wall time.
data:
  splits: [out/lmo/train_pbr]
  models: ../shared/data/lmo/models
  obj_ids: []          # all
  visib_fract_min: 0.1
  cache_frames: 64
model:
  preset: cpu
  decoder_channels: 128   # the lighter decoder of lmo_driller.yaml (3.1 instead of 9.8 GFLOPs)
  decoder_conv_pairs: 2
optim:
  name: ranger
  lr: 1.0e-3
  warmup_steps: 100
  anneal_point: 0.72
train:
  steps: 4000
  batch_size: 8
  seed: 1
  threads: 2
  loader_threads: 2
  prefetch: 4
  checkpoint_every: 200
  log_every: 10
  out: out/lmo/runs/all
