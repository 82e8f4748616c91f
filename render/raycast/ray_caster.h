#pragma once
// Embree 3 behind a small interface: one BVH per mesh (built once), instances of them placed by
// poses in a per-frame scene, and camera rays traced through pixel centres with direction
// z = 1, so that the hit distance is camera z (depth) in mm. Embree and TBB stay in the .cc.
//
// Thread safety: a RayCaster is filled once (add_mesh) and then only read; FrameScene objects
// can be built and traced concurrently from many threads.
#include <cstdint>
#include <memory>
#include <vector>

#include "render/geometry/camera.h"
#include "render/geometry/mesh.h"
#include "render/geometry/pose.h"

namespace rdpn {

/// First hit along one pixel's ray.
struct RayHit {
  float depth_mm = 0;            // camera z of the hit, mm; 0 when nothing is hit
  int32_t instance = -1;         // index into FrameScene's instance list, -1 when nothing is hit
  uint32_t triangle = 0;         // triangle index within the instance's mesh
  float bary_u = 0, bary_v = 0;  // hit = (1-u-v) * v0 + u * v1 + v * v2 (Embree's convention)

  bool hit() const { return instance >= 0; }
};

/// A rectangle of pixels [u0, u1) x [v0, v1) in image coordinates; may extend beyond the image
/// (for amodal silhouettes on an enlarged canvas).
struct PixelRect {
  int u0 = 0, v0 = 0, u1 = 0, v1 = 0;
  int width() const { return u1 - u0; }
  int height() const { return v1 - v0; }
  bool empty() const { return u1 <= u0 || v1 <= v0; }
};

enum class TraceMode {
  kPacket16,  // 4 x 4 pixel blocks traced as 16-wide packets (default: fastest here)
  kSingle,    // one rtcIntersect1 per pixel (the reference path, for benchmarks)
};

class RayCaster {
 public:
  RayCaster();
  ~RayCaster();
  RayCaster(RayCaster&&) noexcept;
  RayCaster& operator=(RayCaster&&) noexcept;

  /// Builds and commits the BVH of `mesh` (object frame, mm); returns its handle (0, 1, ...).
  int add_mesh(const TriangleMesh& mesh);
  int mesh_count() const;

 private:
  friend class FrameScene;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// One placement of a mesh: X_cam = R * (scale .* X_obj) + t, with (R, t) = cam_from_obj. The
/// per-axis scale (default 1) lets one unit mesh serve floors, walls and procedural shapes.
struct MeshInstance {
  int mesh = 0;
  Pose cam_from_obj;
  Eigen::Vector3d scale = Eigen::Vector3d::Ones();
};

/// Up to 16 arbitrary rays (camera frame, mm) in structure-of-arrays layout, for
/// FrameScene::intersect16 / occluded16. Lanes with valid[lane] == 0 are ignored; the others
/// must have valid[lane] == -1. A ray is org + t * dir for t in [tnear, tfar].
struct RayPacket16 {
  alignas(64) int valid[16];
  alignas(64) float org_x[16];
  alignas(64) float org_y[16];
  alignas(64) float org_z[16];
  alignas(64) float dir_x[16];
  alignas(64) float dir_y[16];
  alignas(64) float dir_z[16];
  alignas(64) float tnear[16];
  alignas(64) float tfar[16];
};

/// Blocks of 4 x 4 pixels per row and per column of `rect` (FrameScene::trace_blocks).
inline int trace_blocks_per_row(const PixelRect& rect) {
  return (rect.width() + 3) / 4;
}
inline int trace_blocks_per_column(const PixelRect& rect) {
  return (rect.height() + 3) / 4;
}

class FrameScene {
 public:
  FrameScene(const RayCaster& caster, const std::vector<MeshInstance>& instances);
  /// A scene holding only instance `only` of `instances` (its hits report instance `only`).
  FrameScene(const RayCaster& caster, const std::vector<MeshInstance>& instances, int only);
  ~FrameScene();
  FrameScene(FrameScene&&) noexcept;
  FrameScene& operator=(FrameScene&&) noexcept;

  /// Traces the ray of every pixel of `rect` and writes hits[(v - v0) * rect.width() + (u - u0)].
  /// When `wanted` is given (same layout), only pixels with wanted != 0 are traced; the others
  /// are left untouched. Parallel over blocks of rows; results do not depend on thread count.
  void trace(const Intrinsics& camera, const PixelRect& rect, RayHit* hits,
             const uint8_t* wanted = nullptr, TraceMode mode = TraceMode::kPacket16) const;

  /// Like trace(), but only whether each traced pixel's ray hits anything:
  /// any[(v - v0) * rect.width() + (u - u0)] = 1 exactly where trace() would give a hit, else 0.
  /// Cheaper than trace() (Embree's occlusion query stops at the first hit).
  void trace_any(const Intrinsics& camera, const PixelRect& rect, uint8_t* any,
                 const uint8_t* wanted = nullptr, TraceMode mode = TraceMode::kPacket16) const;

  /// Like trace() without `wanted`, but only for the 4 x 4 pixel blocks of `rect` whose entry
  /// blocks[bv * trace_blocks_per_row(rect) + bu] is non-zero (block (bu, bv) starts at pixel
  /// (u0 + 4 bu, v0 + 4 bv)); the pixels of the other blocks are left untouched. The packets
  /// are those of trace(), so every traced pixel gets exactly the hit that trace() gives it.
  void trace_blocks(const Intrinsics& camera, const PixelRect& rect, RayHit* hits,
                    const uint8_t* blocks, TraceMode mode = TraceMode::kPacket16) const;

  /// Closest hits of the valid lanes of `rays` (hits of invalid lanes are left untouched).
  /// RayHit::depth_mm holds the ray parameter t of the hit (camera z when org = 0 and
  /// dir.z = 1). `coherent` hints that the rays are coherent (e.g. camera rays of a 4 x 4 block).
  /// Safe to call from many threads at once; each ray's result depends only on that ray.
  void intersect16(const RayPacket16& rays, RayHit hits[16], bool coherent = false) const;
  /// Any-hit test of the valid lanes: occluded[lane] = 1 when something lies within
  /// [tnear, tfar] of that ray, else 0 (invalid lanes get 0).
  void occluded16(const RayPacket16& rays, uint8_t occluded[16]) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rdpn
