#include "render/raycast/ray_caster.h"

#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <limits>
#include <mutex>
#include <string>

#include "render/util/error.h"

namespace rdpn {
namespace {

// Embree reports errors through this callback, from inside its C API and possibly on its worker
// threads: it only records them (nothing may be thrown across Embree's C frames), and the
// RayCaster throws after the Embree calls return (EmbreeErrors::throw_if_any). Sticky: a device
// that reported an error keeps failing every later check.
struct EmbreeErrors {
  std::atomic<bool> failed{false};
  std::mutex mutex;
  std::string first;  // the first error's text

  void throw_if_any(const char* during) {
    if (!failed.load(std::memory_order_acquire)) return;
    std::lock_guard<std::mutex> lock(mutex);
    throw InternalError(std::string("Embree error while ") + during + ": " + first);
  }
};

void record_embree_error(void* user, RTCError code, const char* message) {
  if (code == RTC_ERROR_NONE) return;
  auto* errors = static_cast<EmbreeErrors*>(user);
  std::lock_guard<std::mutex> lock(errors->mutex);
  if (errors->failed.load(std::memory_order_relaxed)) return;
  errors->first =
      std::to_string(static_cast<int>(code)) + ": " + (message ? message : "(no message)");
  errors->failed.store(true, std::memory_order_release);
}

constexpr unsigned kInvalidId = RTC_INVALID_GEOMETRY_ID;

// [R diag(scale) | t] in Embree's column-major float3x4 layout.
void instance_to_embree(const MeshInstance& instance, float out[12]) {
  const Pose& pose = instance.cam_from_obj;
  for (int col = 0; col < 3; ++col) {
    for (int row = 0; row < 3; ++row) {
      out[col * 3 + row] = static_cast<float>(pose.R(row, col) * instance.scale(col));
    }
  }
  for (int row = 0; row < 3; ++row) out[9 + row] = static_cast<float>(pose.t_mm(row));
}

}  // namespace

struct RayCaster::Impl {
  RTCDevice device = nullptr;
  std::vector<RTCScene> meshes;
  EmbreeErrors errors;  // the device's error callback writes here (Impl never moves)

  Impl() {
    device = rtcNewDevice(nullptr);
    if (!device) throw InternalError("Embree: rtcNewDevice failed");
    rtcSetDeviceErrorFunction(device, record_embree_error, &errors);
  }
  ~Impl() {
    for (RTCScene scene : meshes) rtcReleaseScene(scene);
    rtcReleaseDevice(device);
  }
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;
};

RayCaster::RayCaster() : impl_(std::make_unique<Impl>()) {}
RayCaster::~RayCaster() = default;
RayCaster::RayCaster(RayCaster&&) noexcept = default;
RayCaster& RayCaster::operator=(RayCaster&&) noexcept = default;

int RayCaster::mesh_count() const {
  return static_cast<int>(impl_->meshes.size());
}

int RayCaster::add_mesh(const TriangleMesh& mesh) {
  RDPN_CHECK(!mesh.vertices_mm.empty() && !mesh.faces.empty()) << "empty mesh";
  RTCScene scene = rtcNewScene(impl_->device);
  // Medium (binned SAH, no spatial splits): measured, the same rays per second as high quality
  // in the label pass and the PBR renderer on the LM-O models, for a fifth of the build (35
  // against 182 ms for the 8 models on two cores: scripts/BENCHMARKS.md), which every run pays.
  rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_MEDIUM);
  RTCGeometry geometry = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
  // rtcSetNewGeometryBuffer pads the buffer itself, as Embree's SSE loads need.
  auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0,
                                                               RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                                               mesh.vertices_mm.size()));
  for (size_t i = 0; i < mesh.vertices_mm.size(); ++i) {
    for (int axis = 0; axis < 3; ++axis) vertices[3 * i + axis] = mesh.vertices_mm[i](axis);
  }
  auto* indices = static_cast<uint32_t*>(
      rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                              3 * sizeof(uint32_t), mesh.faces.size()));
  for (size_t i = 0; i < mesh.faces.size(); ++i) {
    for (int corner = 0; corner < 3; ++corner) indices[3 * i + corner] = mesh.faces[i][corner];
  }
  rtcCommitGeometry(geometry);
  rtcAttachGeometry(scene, geometry);
  rtcReleaseGeometry(geometry);
  rtcCommitScene(scene);
  impl_->meshes.push_back(scene);  // released with the device even if the check below throws
  impl_->errors.throw_if_any("building a mesh's BVH");
  return static_cast<int>(impl_->meshes.size()) - 1;
}

struct FrameScene::Impl {
  RTCScene scene = nullptr;
  ~Impl() {
    if (scene) rtcReleaseScene(scene);
  }
};

namespace {

void attach_instance(RTCDevice device, RTCScene top, RTCScene child, const MeshInstance& placement,
                     unsigned id) {
  RTCGeometry instance = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_INSTANCE);
  rtcSetGeometryInstancedScene(instance, child);
  float transform[12];
  instance_to_embree(placement, transform);
  rtcSetGeometryTransform(instance, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, transform);
  rtcCommitGeometry(instance);
  rtcAttachGeometryByID(top, instance, id);
  rtcReleaseGeometry(instance);
}

RTCScene build_top_scene(RTCDevice device, const std::vector<RTCScene>& meshes,
                         const std::vector<MeshInstance>& instances, int only) {
  RTCScene top = rtcNewScene(device);
  for (size_t i = 0; i < instances.size(); ++i) {
    if (only >= 0 && static_cast<int>(i) != only) continue;
    const int mesh = instances[i].mesh;
    RDPN_CHECK(mesh >= 0 && mesh < static_cast<int>(meshes.size())) << "mesh " << mesh;
    attach_instance(device, top, meshes[mesh], instances[i], static_cast<unsigned>(i));
  }
  rtcCommitScene(top);
  return top;
}

void init_ray(const Intrinsics& camera, int u, int v, RTCRay& ray) {
  const Eigen::Vector3d direction = camera.ray_direction_z1(u, v);
  ray.org_x = ray.org_y = ray.org_z = 0.f;
  ray.dir_x = static_cast<float>(direction.x());
  ray.dir_y = static_cast<float>(direction.y());
  ray.dir_z = 1.f;
  ray.tnear = 0.f;
  ray.tfar = std::numeric_limits<float>::infinity();
  ray.time = 0.f;
  ray.mask = 0xFFFFFFFFu;
  ray.id = 0;
  ray.flags = 0;
}

RayHit hit_from(float tfar, unsigned inst_id, unsigned prim_id, float u, float v) {
  RayHit hit;
  if (inst_id == kInvalidId) return hit;
  hit.depth_mm = tfar;
  hit.instance = static_cast<int32_t>(inst_id);
  hit.triangle = prim_id;
  hit.bary_u = u;
  hit.bary_v = v;
  return hit;
}

/// Where a trace delivers its results: the closest hit of each pixel (`hits`), or only whether
/// its ray hits anything at all (`any`: 1 or 0, from Embree's occlusion query, which tests the
/// same rays against the same triangles and stops at the first hit). One of them is set.
struct TraceOutput {
  RayHit* hits = nullptr;
  uint8_t* any = nullptr;
};

// Traces row v of `rect` with single rays; `band_blocks` (optional) says which 4-pixel blocks.
void trace_row_single(RTCScene scene, const Intrinsics& camera, const PixelRect& rect, int v,
                      const TraceOutput& out, const uint8_t* wanted, const uint8_t* band_blocks) {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  for (int u = rect.u0; u < rect.u1; ++u) {
    const size_t index = static_cast<size_t>(v - rect.v0) * rect.width() + (u - rect.u0);
    if (wanted && !wanted[index]) continue;
    if (band_blocks && !band_blocks[(u - rect.u0) / 4]) continue;
    RTCRayHit ray_hit;
    init_ray(camera, u, v, ray_hit.ray);
    if (out.any) {
      rtcOccluded1(scene, &context, &ray_hit.ray);
      out.any[index] = ray_hit.ray.tfar < 0.f ? 1 : 0;  // Embree sets tfar to -inf on a hit
      continue;
    }
    ray_hit.hit.geomID = kInvalidId;
    ray_hit.hit.instID[0] = kInvalidId;
    rtcIntersect1(scene, &context, &ray_hit);
    out.hits[index] = hit_from(ray_hit.ray.tfar, ray_hit.hit.instID[0], ray_hit.hit.primID,
                               ray_hit.hit.u, ray_hit.hit.v);
  }
}

/// Ray directions (z = 1) of the pixels of a rectangle, as float: x per column, y per row. The
/// same values as init_ray's (double, then rounded to float).
struct RectDirections {
  std::vector<float> x, y;

  RectDirections(const Intrinsics& camera, const PixelRect& rect) {
    x.resize(static_cast<size_t>(rect.width()));
    y.resize(static_cast<size_t>(rect.height()));
    for (int u = rect.u0; u < rect.u1; ++u) {
      x[u - rect.u0] = static_cast<float>(camera.ray_direction_z1(u, 0).x());
    }
    for (int v = rect.v0; v < rect.v1; ++v) {
      y[v - rect.v0] = static_cast<float>(camera.ray_direction_z1(0, v).y());
    }
  }
};

// Traces the 4-row band starting at v0 as 4 x 4 packets; `band_blocks` (optional) says which
// blocks of the band to trace.
void trace_band_packet16(RTCScene scene, const RectDirections& directions, const PixelRect& rect,
                         int v0, const TraceOutput& out, const uint8_t* wanted,
                         const uint8_t* band_blocks) {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  alignas(64) RTCRayHit16 packet;
  alignas(64) int valid[16];
  size_t index_of[16];
  for (int u0 = rect.u0, block = 0; u0 < rect.u1; u0 += 4, ++block) {
    if (band_blocks && !band_blocks[block]) continue;
    int active = 0;
    for (int lane = 0; lane < 16; ++lane) {
      const int u = u0 + (lane & 3);
      const int v = v0 + (lane >> 2);
      valid[lane] = 0;
      if (u >= rect.u1 || v >= rect.v1) continue;
      const size_t index = static_cast<size_t>(v - rect.v0) * rect.width() + (u - rect.u0);
      if (wanted && !wanted[index]) continue;
      valid[lane] = -1;
      index_of[lane] = index;
      ++active;
      packet.ray.org_x[lane] = packet.ray.org_y[lane] = packet.ray.org_z[lane] = 0.f;
      packet.ray.dir_x[lane] = directions.x[u - rect.u0];
      packet.ray.dir_y[lane] = directions.y[v - rect.v0];
      packet.ray.dir_z[lane] = 1.f;
      packet.ray.tnear[lane] = 0.f;
      packet.ray.tfar[lane] = std::numeric_limits<float>::infinity();
      packet.ray.time[lane] = 0.f;
      packet.ray.mask[lane] = 0xFFFFFFFFu;
      packet.ray.id[lane] = lane;
      packet.ray.flags[lane] = 0;
      packet.hit.geomID[lane] = kInvalidId;
      packet.hit.instID[0][lane] = kInvalidId;
    }
    if (active == 0) continue;
    if (out.any) {
      // Without the coherent hint: Embree 3.13's coherent occlusion path was found to take
      // minutes for one frame here.
      RTCIntersectContext any_context;
      rtcInitIntersectContext(&any_context);
      rtcOccluded16(valid, scene, &any_context, &packet.ray);
      for (int lane = 0; lane < 16; ++lane) {
        if (valid[lane]) out.any[index_of[lane]] = packet.ray.tfar[lane] < 0.f ? 1 : 0;
      }
      continue;
    }
    rtcIntersect16(valid, scene, &context, &packet);
    for (int lane = 0; lane < 16; ++lane) {
      if (!valid[lane]) continue;
      out.hits[index_of[lane]] =
          hit_from(packet.ray.tfar[lane], packet.hit.instID[0][lane], packet.hit.primID[lane],
                   packet.hit.u[lane], packet.hit.v[lane]);
    }
  }
}

/// Traces `rect` (pixels with `wanted`, blocks with `blocks`, both optional) in parallel over
/// bands of 4 rows: each pixel's result depends only on its ray (and its packet's rays).
void trace_rect(RTCScene scene, const Intrinsics& camera, const PixelRect& rect,
                const TraceOutput& out, const uint8_t* wanted, const uint8_t* blocks,
                TraceMode mode) {
  if (rect.empty()) return;
  const RectDirections directions(camera, rect);
  const int bands = trace_blocks_per_column(rect);
  const int per_row = trace_blocks_per_row(rect);
  tbb::parallel_for(
      tbb::blocked_range<int>(0, bands, 4), [&](const tbb::blocked_range<int>& range) {
        for (int band = range.begin(); band != range.end(); ++band) {
          const int v0 = rect.v0 + 4 * band;
          const uint8_t* band_blocks =
              blocks ? blocks + static_cast<size_t>(band) * per_row : nullptr;
          if (mode == TraceMode::kPacket16) {
            trace_band_packet16(scene, directions, rect, v0, out, wanted, band_blocks);
            continue;
          }
          for (int v = v0; v < std::min(v0 + 4, rect.v1); ++v) {
            trace_row_single(scene, camera, rect, v, out, wanted, band_blocks);
          }
        }
      });
}

}  // namespace

FrameScene::FrameScene(const RayCaster& caster, const std::vector<MeshInstance>& instances)
    : FrameScene(caster, instances, -1) {}

FrameScene::FrameScene(const RayCaster& caster, const std::vector<MeshInstance>& instances,
                       int only)
    : impl_(std::make_unique<Impl>()) {
  impl_->scene = build_top_scene(caster.impl_->device, caster.impl_->meshes, instances, only);
  caster.impl_->errors.throw_if_any("building a frame's scene");
}

FrameScene::~FrameScene() = default;
FrameScene::FrameScene(FrameScene&&) noexcept = default;
FrameScene& FrameScene::operator=(FrameScene&&) noexcept = default;

void FrameScene::trace(const Intrinsics& camera, const PixelRect& rect, RayHit* hits,
                       const uint8_t* wanted, TraceMode mode) const {
  trace_rect(impl_->scene, camera, rect, TraceOutput{hits, nullptr}, wanted, nullptr, mode);
}

void FrameScene::trace_any(const Intrinsics& camera, const PixelRect& rect, uint8_t* any,
                           const uint8_t* wanted, TraceMode mode) const {
  RDPN_CHECK(any != nullptr) << "trace_any without output";
  trace_rect(impl_->scene, camera, rect, TraceOutput{nullptr, any}, wanted, nullptr, mode);
}

void FrameScene::trace_blocks(const Intrinsics& camera, const PixelRect& rect, RayHit* hits,
                              const uint8_t* blocks, TraceMode mode) const {
  RDPN_CHECK(blocks != nullptr) << "trace_blocks without blocks";
  trace_rect(impl_->scene, camera, rect, TraceOutput{hits, nullptr}, nullptr, blocks, mode);
}

namespace {

void load_packet(const RayPacket16& rays, RTCRay16& ray) {
  for (int lane = 0; lane < 16; ++lane) {
    ray.org_x[lane] = rays.org_x[lane];
    ray.org_y[lane] = rays.org_y[lane];
    ray.org_z[lane] = rays.org_z[lane];
    ray.dir_x[lane] = rays.dir_x[lane];
    ray.dir_y[lane] = rays.dir_y[lane];
    ray.dir_z[lane] = rays.dir_z[lane];
    ray.tnear[lane] = rays.tnear[lane];
    ray.tfar[lane] = rays.tfar[lane];
    ray.time[lane] = 0.f;
    ray.mask[lane] = 0xFFFFFFFFu;
    ray.id[lane] = static_cast<unsigned>(lane);
    ray.flags[lane] = 0;
  }
}

}  // namespace

void FrameScene::intersect16(const RayPacket16& rays, RayHit hits[16], bool coherent) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  if (coherent) context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  alignas(64) RTCRayHit16 packet;
  load_packet(rays, packet.ray);
  for (int lane = 0; lane < 16; ++lane) {
    packet.hit.geomID[lane] = kInvalidId;
    packet.hit.instID[0][lane] = kInvalidId;
  }
  rtcIntersect16(rays.valid, impl_->scene, &context, &packet);
  for (int lane = 0; lane < 16; ++lane) {
    if (!rays.valid[lane]) continue;
    hits[lane] = hit_from(packet.ray.tfar[lane], packet.hit.instID[0][lane],
                          packet.hit.primID[lane], packet.hit.u[lane], packet.hit.v[lane]);
  }
}

void FrameScene::occluded16(const RayPacket16& rays, uint8_t occluded[16]) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  alignas(64) RTCRay16 packet;
  load_packet(rays, packet);
  rtcOccluded16(rays.valid, impl_->scene, &context, &packet);
  // Embree sets tfar to -inf for occluded rays.
  for (int lane = 0; lane < 16; ++lane) {
    occluded[lane] = rays.valid[lane] && packet.tfar[lane] < 0.f ? 1 : 0;
  }
}

}  // namespace rdpn
