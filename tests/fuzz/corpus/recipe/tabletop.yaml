# Tabletop scenes: the 8 LM-O objects and procedural distractors standing upright (object +z up)
# on a table in a room, random yaw, at least 20 mm between footprints; cameras on a shell above
# the table top. Models: relative to this file (see lmo_pbr.yaml).
seed: 2
split: train_tabletop
scenes: 500
views: 20

targets:
  models: ../../shared/data/lmo/models
  obj_ids: all
  per_scene: [5, 8]

distractors:
  shapes: [box, cylinder, cone, torus]
  shapes_per_scene: [2, 6]
  shape_size_mm: [40, 140]

placement:
  mode: upright
  room: {size_mm: 4000, wall_height_mm: 2000}
  upright:
    table: true
    table_width_mm: 1000
    table_depth_mm: 700
    table_height_mm: 750
    area_fraction: 0.6
    min_spacing_mm: 20

camera:
  intrinsics: lmo
  radius_mm: [500, 1100]
  elevation_deg: [15, 75]
  roll_deg: [-15, 15]
  look_at_jitter_mm: 40
  min_distance_mm: 250

lights:
  area: {count: 1, size_mm: [600, 1200], height_mm: [1800, 2000], radiance: [2, 5]}
  point: {count: [1, 2], intensity: [0.5, 2], radius_mm: [800, 1400], elevation_deg: [20, 80]}
  environment: [0.03, 0.08]

render: {spp: 16}

sensor:
  depth: structured_light
  color: {noise_sigma: [0, 2]}
