# The paper's setting (DESIGN.md section 5): input 256, ResNet-34, K = 32, Ranger at lr 1e-4,
# batch 24, warm-up, flat, cosine decay from 72 % of the steps. Meant for a GPU
# (--device cuda with a CUDA build of LibTorch); on two CPU cores a step takes about a minute.
data:
  splits: [out/dataset/train_pbr]
model:
  preset: paper
optim:
  name: ranger
  lr: 1.0e-4
  warmup_steps: 1000
train:
  steps: 160000
  batch_size: 24
  threads: 2
  loader_threads: 4
  checkpoint_every: 2000
  log_every: 50
  out: out/train/paper
