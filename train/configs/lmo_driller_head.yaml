# The driller with the head phase (issue 18): 7000 head-phase steps of 32 samples on exact maps
# at random rotations among the frame's other instances with the structured-light depth (677-824
# s on two idle cores with head.render: sparse), then 4200 end-to-end steps of 8 in which the
# head also keeps reading the batch's own corrupted exact maps (head.exact_weight): issue 18's
# hour, 53.0 minutes in all on two idle cores with every frame cached (train/RESULTS.md run
# c1000; 63.2 and 67.3 min before the cache; 4800 steps gave the head no more: run c4800).
# Camera xyz divided by the zoom ratio as the official loader does. Every 400th checkpoint is
# kept for the accuracy curve (scripts/accuracy_lmo.sh curve).
# Otherwise as lmo_driller.yaml below:
# Issue 7's one-object accuracy run: the LM-O driller (obj 8) alone, `cpu` preset (input 128,
# ResNet-18, K = 32), trained from scratch on scenes of scenes/lmo_pbr.yaml rendered by
# scripts/accuracy_lmo.sh into out/lmo/train_pbr, tested on scenes/lmo_pbr_test.yaml
# (another seed, unseen floor / wall textures). 3200 steps of 8 samples: measured 8.0-8.5
# samples/s on two otherwise idle cores (about 52 minutes); 5324 s wall when it shared the cores.
data:
  splits: [out/lmo/train_pbr]
  models: ../shared/data/lmo/models
  obj_ids: [8]
  visib_fract_min: 0.1
  # Every frame of the 40 training scenes (1000 x 7.1 MB decoded: about 8 GB of memory): the
  # end-to-end steps then decode no PNG or EXR after the first epoch, 1.22x the samples per
  # second of 64 frames on two cores with the same losses (scripts/bench_frame_cache.sh). Lower
  # it on a machine with less memory; results do not depend on it.
  cache_frames: 1000
model:
  preset: cpu
  # The cpu preset's decoder (256 channels, three pairs of 3x3 convs at 32 x 32) is 86 % of its
  # 9.8 GFLOPs per sample; 128 channels and two pairs make the network 3.1 GFLOPs, so a fixed
  # hour of two cores sees about three times the samples (the budget, not capacity, limits here).
  decoder_channels: 128
  decoder_conv_pairs: 2
  xyz_input: zoom
  # SITE's z as an offset from the visible depth of the input (train/RESULTS.md, run z: the head
  # 46.8 -> 50.5 % ADD(-S) 0.1 d at the hour's end, on exact maps 66.8 -> 85.8 %).
  site_z: input_depth
head:
  steps: 7000
  batch_size: 32
  lr: 1.0e-3
  exact_weight: 1
optim:
  name: ranger
  lr: 1.0e-3
  warmup_steps: 100
  anneal_point: 0.72
train:
  steps: 4200
  batch_size: 8
  seed: 1
  threads: 2
  loader_threads: 2
  prefetch: 4
  checkpoint_every: 200
  keep_every: 400
  log_every: 10
  out: out/lmo/runs/driller_head
