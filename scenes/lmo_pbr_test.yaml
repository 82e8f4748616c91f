# LM-O held-out TEST scenes (issue 7's accuracy runs): lmo_pbr.yaml with another seed, its own
# split name, 8 scenes x 25 views = 200 frames, and floor / wall / distractor patterns that the
# training recipe never draws (checker, tiles). Everything else is lmo_pbr.yaml's, below.
#
# LM-O training scenes in the manner of the BOP challenge's "PBR" sets (BlenderProc's recipe):
# the 8 LM-O objects dropped with physics into a room with procedural distractors, random PBR
# materials, a ceiling area light and a point light, cameras on a shell looking at the objects,
# Primesense (LM-O) intrinsics at 640 x 480, structured-light depth noise.
#
# Models: relative paths are relative to this file, so ../../shared/data/lmo/models is
# ../shared/data/lmo/models beside the project root (the BOP LM-O models folder). Override with
# `rdpn-render scenes --recipe scenes/lmo_pbr.yaml --models DIR`.
seed: 1001
split: test_pbr
scenes: 8               # x 25 views = 200 frames
views: 25
depth_scale: 0.1

targets:
  models: ../../shared/data/lmo/models
  obj_ids: all          # 1 5 6 8 9 10 11 12
  per_scene: 8

distractors:
  shapes: [box, cylinder, sphere, torus, cone]
  shapes_per_scene: [6, 12]
  shape_size_mm: [40, 160]

placement:
  mode: physics
  room: {size_mm: 4000, wall_height_mm: 2000}
  physics:
    drop_area_mm: 400
    drop_height_mm: [50, 600]
    time_step_s: 0.004166667
    min_time_s: 1.0
    max_time_s: 6.0
    friction: 0.9
    linear_damping: 0.6
    angular_damping: 0.6

camera:
  intrinsics: lmo
  radius_mm: [610, 1240]
  elevation_deg: [5, 89]
  roll_deg: [-45, 45]
  look_at_jitter_mm: 30
  min_distance_mm: 300

materials:
  roughness: [0.2, 0.9]
  metallic: [0, 0.3]
  specular: [0.3, 0.7]
  tint_jitter: 0.1
  surface_value: [0.15, 0.85]
  surface_scale_mm: [30, 400]
  surface_patterns: [checker, tiles]        # never drawn by lmo_pbr.yaml

lights:
  area: {count: 1, size_mm: [500, 1500], height_mm: [1700, 2000], radiance: [2, 6]}
  point: {count: 1, intensity: [0.5, 3], radius_mm: [1000, 1500], elevation_deg: [5, 89]}
  color_jitter: 0.15
  environment: [0.02, 0.08]

render:
  shading: pbr
  spp: 16                   # at most: adaptive sampling stops most pixels after 2
  adaptive_threshold: 0.025  # scripts/bench_pbr_noise.sh: less noise than 8 spp in each frame, 0.64x the time
  adaptive_min_samples: 2
  shadows: true
  area_light_samples: 1
  tone_map: aces

sensor:
  depth: structured_light
  color: {noise_sigma: [0, 2], blur_sigma_px: [0, 0.6]}
