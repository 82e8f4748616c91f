# A short training run of the `cpu` preset (input 128, ResNet-18, K = 32) on the split that the
# main job renders from assets/ (scripts/run_main.sh: out/dataset/train_pbr). About 1.7 s per
# step of 8 samples on two cores: 200 steps take about 6 minutes. Override any key with
# --set, e.g. --set train.steps=50 --set train.out=out/train.
data:
  splits: [out/dataset/train_pbr]   # models: out/dataset/models (the split's DATASET/models)
  visib_fract_min: 0.1
model:
  preset: cpu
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
  out: out/train/cpu_small
