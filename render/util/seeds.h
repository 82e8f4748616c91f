#pragma once
// Every seed of a dataset, derived from the master seed by purpose: one place, so that no two
// purposes share a stream by accident and no formula is copied by hand (DESIGN.md section 3:
// every random choice of a scene comes from (master seed, scene id); per-pixel values from
// hashes of (view seed, pixel, sample, purpose) inside the renderers).
#include <cstdint>

#include "render/util/random.h"

namespace rdpn::seeds {

/// Independent generator streams of a recipe scene: one per kind of choice, so that e.g. a
/// change of the light ranges does not move the objects.
enum class SceneStream : uint64_t {
  kContent = 1,
  kPlacement = 2,
  kMaterials = 3,
  kLights = 4,
  kCameras = 5,
};

/// The generator of one kind of choice of recipe scene `scene_id`.
inline Rng scene(uint64_t master, SceneStream stream, int scene_id) {
  return Rng(mix64(master ^ mix64(0x5CE4E000ull + static_cast<uint64_t>(stream))),
             static_cast<uint64_t>(scene_id));
}

/// The seed of view `view` of scene `scene_id`: its sample jitter, sensor noise, background.
inline uint64_t view(uint64_t master, int scene_id, int view) {
  return mix64(master ^ mix64(static_cast<uint64_t>(scene_id) * 1000003ull + view));
}

/// What a view's seed feeds besides the renderer's per-pixel hashes.
enum class ViewStream : uint64_t {
  kDepthNoise = 0xDE97,     // the depth sensor model (sensor_noise.h)
  kColorEffects = 0xC0104,  // the colour effects' per-pixel noise
};

inline uint64_t of_view(uint64_t view_seed, ViewStream stream) {
  return mix64(view_seed ^ static_cast<uint64_t>(stream));
}

/// The generator of a view's colour-effect strengths (noise, shot noise, blur, JPEG quality).
inline Rng view_effects(uint64_t view_seed) {
  return Rng(view_seed, 0xC010ull);
}

// ---- training (rdpn-train) ----

/// The Dynamic Zoom-In and augmentation of sample `g` of a training sample stream.
inline Rng training_sample(uint64_t stream_seed, int64_t g) {
  return Rng(stream_seed, static_cast<uint64_t>(g));
}

/// The order of the samples in epoch `epoch` of a training sample stream.
inline Rng epoch_order(uint64_t stream_seed, int64_t epoch) {
  return Rng(stream_seed, 0x8000000000000000ull + static_cast<uint64_t>(epoch));
}

/// The head phase's sample stream (its batches differ in size and kind from the end-to-end
/// phase's, whose stream seed is the training seed itself).
inline uint64_t head_phase_stream(uint64_t train_seed) {
  return train_seed + 0x4EAD;
}

/// The training seed of shard `shard` of a step's batch (a data-parallel rank's micro-batch) for
/// what each shard draws alone (the head-phase map corruption); shard 0 keeps the seed, so that
/// one process in one pass draws what it always drew.
inline uint64_t shard_seed(uint64_t train_seed, int shard) {
  return shard == 0 ? train_seed : mix64(train_seed ^ mix64(0x2A4C0000ull + shard));
}

/// The corruption of the head-phase maps of update `step` (training/head_maps.h).
inline uint64_t head_map_corruption(uint64_t train_seed, int64_t step) {
  return train_seed * 0x9E3779B97F4A7C15ull + static_cast<uint64_t>(step);
}

}  // namespace rdpn::seeds
