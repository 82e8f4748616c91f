# Flying scenes: the 8 LM-O objects and procedural distractors at random orientations in a ball,
# no room, seen from every direction (elevation -90..90) over a dim uniform background.
# Models: relative to this file (see lmo_pbr.yaml).
seed: 3
split: train_flying
scenes: 500
views: 10

targets:
  models: ../../shared/data/lmo/models
  obj_ids: all
  per_scene: [3, 8]

distractors:
  shapes_per_scene: [0, 4]
  shape_size_mm: [30, 120]

placement:
  mode: flying
  flying: {spacing_mm: 10}

camera:
  intrinsics: lmo
  radius_mm: [550, 1000]
  roll_deg: [-180, 180]
  look_at_jitter_mm: 40
  min_distance_mm: 200

lights:
  area: {count: 0}
  point: {count: [1, 3], intensity: [0.5, 2.5], radius_mm: [800, 1500], elevation_deg: [-60, 90]}
  environment: [0.05, 0.2]

render: {spp: 8}

sensor:
  depth: structured_light
