# A small, fast recipe (the main job and smoke tests): the project's own models (assets/, built
# into ../out/dataset/models by scripts/run_main.sh; relative to this file) dropped with physics
# with a few procedural distractors, 320 x 240, 4 samples per pixel. Depth noise is off so that
# `rdpn-render verify` can compare the depth PNGs with the labels exactly.
seed: 1
split: train_pbr
scenes: 12
views: 5

targets:
  models: ../out/dataset/models
  per_scene: [3, 5]

distractors:
  shapes_per_scene: [2, 4]
  shape_size_mm: [30, 90]

placement:
  mode: physics
  room: {size_mm: 3000, wall_height_mm: 1500}
  physics: {drop_area_mm: 250, drop_height_mm: [50, 350], max_time_s: 4}

camera:
  intrinsics: lmo
  image_size: [320, 240]
  radius_mm: [450, 800]
  elevation_deg: [15, 80]
  min_distance_mm: 200

lights:
  area: {count: 1, size_mm: [500, 1000], height_mm: [1300, 1500], radiance: [3, 6]}
  point: {count: 1, intensity: [0.5, 2], radius_mm: [800, 1200]}

render: {spp: 4}

sensor:
  depth: none
  color: {noise_sigma: [0, 1.5]}
