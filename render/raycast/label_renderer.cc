#include "render/raycast/label_renderer.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstring>

#include "render/io/image_io.h"
#include "render/util/error.h"
#include "render/util/object_pool.h"

namespace rdpn {

/// Working buffers of one render_into call.
struct LabelRenderer::Scratch {
  std::vector<uint8_t> blocks;         // the label pass's 4 x 4 blocks to trace (image)
  std::vector<uint8_t> state, wanted;  // amodal_silhouette, per pixel of an instance's box
  std::vector<uint8_t> hit;            // amodal_silhouette, per pixel of an instance's box
};

/// Scratch buffers of finished render_into calls, handed out again (thread-safe).
class LabelRenderer::ScratchPool : public ObjectPool<Scratch> {};

namespace {

/// The bounding box of a mesh's vertices (as ModelInfo's min_mm, size_mm; nothing else set).
ModelInfo mesh_box(const TriangleMesh& mesh) {
  ModelInfo box;
  if (mesh.vertices_mm.empty()) return box;
  Eigen::Vector3f lo = mesh.vertices_mm.front();
  Eigen::Vector3f hi = lo;
  for (const Eigen::Vector3f& vertex : mesh.vertices_mm) {
    lo = lo.cwiseMin(vertex);
    hi = hi.cwiseMax(vertex);
  }
  box.min_mm = lo.cast<double>();
  box.size_mm = hi.cast<double>() - box.min_mm;
  return box;
}

}  // namespace

LabelRenderer::LabelRenderer(const ObjectDb& db)
    : db_(db), scratch_(std::make_unique<ScratchPool>()) {
  for (const auto& [obj_id, model] : db.objects()) {
    mesh_of_obj_[obj_id] = caster_.add_mesh(model.mesh);
    mesh_box_of_obj_[obj_id] = mesh_box(model.mesh);
  }
}

LabelRenderer::~LabelRenderer() = default;
LabelRenderer::LabelRenderer(LabelRenderer&&) noexcept = default;

int LabelRenderer::add_extra_mesh(TriangleMesh mesh) {
  caster_mesh_of_extra_.push_back(caster_.add_mesh(mesh));
  extra_meshes_.push_back(std::move(mesh));
  return static_cast<int>(extra_meshes_.size()) - 1;
}

FrameScene LabelRenderer::frame_scene(const std::vector<GtInstance>& instances,
                                      const std::vector<ExtraInstance>& extras) const {
  return FrameScene(caster_, mesh_instances(instances, extras));
}

const TriangleMesh& LabelRenderer::mesh_at(int index, const std::vector<GtInstance>& instances,
                                           const std::vector<ExtraInstance>& extras) const {
  const int count = static_cast<int>(instances.size());
  if (index < count) return db_.at(instances[index].obj_id).mesh;
  RDPN_CHECK(index - count < static_cast<int>(extras.size())) << "scene index " << index;
  return extra_meshes_.at(extras[index - count].mesh);
}

std::vector<MeshInstance> LabelRenderer::mesh_instances(
    const std::vector<GtInstance>& instances, const std::vector<ExtraInstance>& extras) const {
  std::vector<MeshInstance> meshes;
  meshes.reserve(instances.size() + extras.size());
  for (const GtInstance& instance : instances) {
    const auto found = mesh_of_obj_.find(instance.obj_id);
    if (found == mesh_of_obj_.end()) {
      throw_input_error("scene ground truth", "obj_id", "an object of the models folder",
                        std::to_string(instance.obj_id));
    }
    meshes.push_back({found->second, instance.cam_from_obj});
  }
  for (const ExtraInstance& extra : extras) {
    RDPN_CHECK(extra.mesh >= 0 && extra.mesh < static_cast<int>(caster_mesh_of_extra_.size()))
        << "extra mesh handle " << extra.mesh;
    meshes.push_back({caster_mesh_of_extra_[extra.mesh], extra.cam_from_obj, extra.scale});
  }
  return meshes;
}

Intrinsics window_camera(const Intrinsics& camera, const PixelRect& rect) {
  Intrinsics window = camera;
  window.cx -= rect.u0;
  window.cy -= rect.v0;
  window.width = rect.width();
  window.height = rect.height();
  return window;
}

PixelRect bop_canvas(const Intrinsics& camera) {
  return {-camera.width, -camera.height, 2 * camera.width, 2 * camera.height};
}

PixelRect projected_box(const Intrinsics& camera, const ModelInfo& info, const Pose& cam_from_obj,
                        const PixelRect& canvas) {
  double u_min = 1e30, v_min = 1e30, u_max = -1e30, v_max = -1e30;
  for (int corner = 0; corner < 8; ++corner) {
    const Eigen::Vector3d offset((corner & 1) ? info.size_mm.x() : 0.0,
                                 (corner & 2) ? info.size_mm.y() : 0.0,
                                 (corner & 4) ? info.size_mm.z() : 0.0);
    const Eigen::Vector3d xyz_cam = cam_from_obj.apply(info.min_mm + offset);
    if (xyz_cam.z() <= 1e-3) return canvas;  // the box reaches behind the camera
    const Eigen::Vector2d uv = camera.project(xyz_cam);
    u_min = std::min(u_min, uv.x());
    v_min = std::min(v_min, uv.y());
    u_max = std::max(u_max, uv.x());
    v_max = std::max(v_max, uv.y());
  }
  // A pixel centre (u, v) can only see the model if it lies within the projected box: one pixel
  // of margin covers rounding in the float transform.
  auto clamp = [](double value, int lo, int hi) {
    return static_cast<int>(std::clamp(value, static_cast<double>(lo), static_cast<double>(hi)));
  };
  PixelRect rect;
  rect.u0 = clamp(std::floor(u_min) - 1, canvas.u0, canvas.u1);
  rect.v0 = clamp(std::floor(v_min) - 1, canvas.v0, canvas.v1);
  rect.u1 = clamp(std::ceil(u_max) + 2, canvas.u0, canvas.u1);
  rect.v1 = clamp(std::ceil(v_max) + 2, canvas.v0, canvas.v1);
  return rect;
}

namespace {

/// Label maps and hit of pixels [index, index + count) that nothing was traced for: background.
void clear_span(size_t index, size_t count, std::vector<RayHit>& hits, LabelImage& labels) {
  std::fill_n(hits.begin() + index, count, RayHit{});
  for (std::vector<uint32_t>* map : {&labels.instance, &labels.region}) {
    std::fill_n(map->begin() + index, count, 0u);
  }
  for (std::vector<float>* map : {&labels.depth_mm, &labels.obj_x, &labels.obj_y, &labels.obj_z,
                                  &labels.res_x, &labels.res_y, &labels.res_z}) {
    std::fill_n(map->begin() + index, count, 0.0f);
  }
}

/// Every label map of the traced pixels [index, index + count) from their primary hits (all
/// written: zeros where nothing or extra geometry was hit). models[i] is the model of instance i.
void fill_span(const std::vector<const ObjectModel*>& models, const std::vector<RayHit>& hits,
               size_t index, size_t count, LabelImage& labels) {
  const size_t end = index + count;
  // The faces and vertices of the hit triangles are mostly cache misses: the face of the pixel
  // kFaceAhead ahead and the vertices of the one kVertexAhead ahead are prefetched.
  constexpr size_t kFaceAhead = 16, kVertexAhead = 8;
  auto mesh_of = [&](const RayHit& hit) -> const TriangleMesh* {
    return hit.hit() && hit.instance < static_cast<int>(models.size()) ? &models[hit.instance]->mesh
                                                                       : nullptr;
  };
  for (size_t ahead = index; ahead < std::min(end, index + kFaceAhead); ++ahead) {
    if (const TriangleMesh* mesh = mesh_of(hits[ahead])) {
      __builtin_prefetch(&mesh->faces[hits[ahead].triangle]);
    }
  }
  for (; index < end; ++index) {
    if (index + kFaceAhead < end) {
      const RayHit& ahead = hits[index + kFaceAhead];
      if (const TriangleMesh* mesh = mesh_of(ahead)) {
        __builtin_prefetch(&mesh->faces[ahead.triangle]);
      }
    }
    if (index + kVertexAhead < end) {
      const RayHit& ahead = hits[index + kVertexAhead];
      if (const TriangleMesh* mesh = mesh_of(ahead)) {
        for (const uint32_t vertex : mesh->faces[ahead.triangle]) {
          __builtin_prefetch(&mesh->vertices_mm[vertex]);
        }
      }
    }
    const RayHit& hit = hits[index];
    labels.depth_mm[index] = hit.depth_mm;  // 0 when nothing is hit
    // Nothing hit, or extra geometry: no labels.
    if (!hit.hit() || hit.instance >= static_cast<int>(models.size())) {
      labels.instance[index] = 0;
      labels.region[index] = 0;
      labels.obj_x[index] = labels.obj_y[index] = labels.obj_z[index] = 0.0f;
      labels.res_x[index] = labels.res_y[index] = labels.res_z[index] = 0.0f;
      continue;
    }
    const ObjectModel* model = models[hit.instance];
    const auto& face = model->mesh.faces[hit.triangle];
    const Eigen::Vector3f& a = model->mesh.vertices_mm[face[0]];
    const Eigen::Vector3f& b = model->mesh.vertices_mm[face[1]];
    const Eigen::Vector3f& c = model->mesh.vertices_mm[face[2]];
    const float w = 1.f - hit.bary_u - hit.bary_v;
    const Eigen::Vector3f xyz_obj = w * a + hit.bary_u * b + hit.bary_v * c;
    const int anchor = model->anchors.nearest(xyz_obj);
    const Eigen::Vector3f residual = xyz_obj - model->anchors[anchor];
    labels.instance[index] = static_cast<uint32_t>(hit.instance) + 1;
    labels.obj_x[index] = xyz_obj.x();
    labels.obj_y[index] = xyz_obj.y();
    labels.obj_z[index] = xyz_obj.z();
    labels.region[index] = static_cast<uint32_t>(anchor) + 1;
    labels.res_x[index] = residual.x();
    labels.res_y[index] = residual.y();
    labels.res_z[index] = residual.z();
  }
}

/// Label maps of rows [v_begin, v_end): filled from the hits in the traced 4 x 4 blocks
/// (`blocks`, per_row per band), background (and a miss in `hits`) in the others, where they are
/// not background already: outside a known `previous` extent they are.
void fill_label_rows(const std::vector<const ObjectModel*>& models, const uint8_t* blocks,
                     int per_row, const LabelExtent& previous, int v_begin, int v_end,
                     std::vector<RayHit>& hits, LabelImage& labels) {
  const int width = labels.width;
  for (int v = v_begin; v < v_end; ++v) {
    const uint8_t* band = blocks + static_cast<size_t>(v / 4) * per_row;
    const size_t row = static_cast<size_t>(v) * width;
    const int old_begin = previous.known() ? previous.begin[v] : 0;
    const int old_end = previous.known() ? previous.end[v] : width;
    for (int begin = 0; begin < per_row;) {
      int end = begin + 1;
      while (end < per_row && (band[end] != 0) == (band[begin] != 0)) ++end;
      const int u0 = 4 * begin, u1 = std::min(4 * end, width);
      if (band[begin]) {
        fill_span(models, hits, row + u0, static_cast<size_t>(u1 - u0), labels);
      } else {
        const int c0 = std::max(u0, old_begin), c1 = std::min(u1, old_end);
        if (c0 < c1) clear_span(row + c0, static_cast<size_t>(c1 - c0), hits, labels);
      }
      begin = end;
    }
  }
}

/// The extent of the label maps that fill_label_rows makes from `blocks`: in each row, from the
/// first traced block to the end of the last one.
void blocks_extent(const uint8_t* blocks, int per_row, int width, int height, LabelExtent& extent) {
  extent.begin.assign(static_cast<size_t>(height), 0);
  extent.end.assign(static_cast<size_t>(height), 0);
  for (int v = 0; v < height; v += 4) {
    const uint8_t* band = blocks + static_cast<size_t>(v / 4) * per_row;
    int first = 0, last = per_row - 1;
    while (first < per_row && !band[first]) ++first;
    while (last >= first && !band[last]) --last;
    if (first > last) continue;
    for (int row = v; row < std::min(v + 4, height); ++row) {
      extent.begin[row] = 4 * first;
      extent.end[row] = std::min(4 * (last + 1), width);
    }
  }
}

/// Marks the 4 x 4 blocks of the image (blocks_per_row of them per band) that the primary rays
/// of the frame need: those meeting the projected mesh box of an instance, every block when
/// there is extra geometry (it has no box). Other pixels cannot hit anything.
void mark_blocks(const Intrinsics& camera, const std::vector<const ModelInfo*>& boxes,
                 const std::vector<GtInstance>& instances, bool extras,
                 std::vector<uint8_t>& blocks) {
  const PixelRect image{0, 0, camera.width, camera.height};
  const int per_row = trace_blocks_per_row(image);
  blocks.assign(static_cast<size_t>(per_row) * trace_blocks_per_column(image), extras ? 1 : 0);
  if (extras) return;
  for (size_t i = 0; i < instances.size(); ++i) {
    const PixelRect box = projected_box(camera, *boxes[i], instances[i].cam_from_obj, image);
    if (box.empty()) continue;
    for (int bv = box.v0 / 4; bv <= (box.v1 - 1) / 4; ++bv) {
      uint8_t* band = blocks.data() + static_cast<size_t>(bv) * per_row;
      std::fill(band + box.u0 / 4, band + (box.u1 - 1) / 4 + 1, uint8_t{1});
    }
  }
}

/// Makes result.mask a zero image of the camera's size. Pixels it holds alone (not shared with
/// another cv::Mat) are reused, and then only the box of the silhouette they hold (result as the
/// last amodal_silhouette left it) is cleared.
void clear_silhouette(const Intrinsics& camera, AmodalSilhouette& result) {
  cv::Mat& mask = result.mask;
  const bool reusable = mask.rows == camera.height && mask.cols == camera.width &&
                        mask.type() == CV_8U && mask.isContinuous() && mask.u != nullptr &&
                        mask.u->refcount == 1;
  if (!reusable) {
    mask = cv::Mat::zeros(camera.height, camera.width, CV_8U);
    return;
  }
  if (result.px_count_all == 0) return;  // nothing was set
  const std::array<int, 4>& box = result.bbox_obj;
  const int u0 = std::max(box[0], 0), u1 = std::min(box[0] + box[2] + 1, camera.width);
  for (int v = std::max(box[1], 0); v < std::min(box[1] + box[3] + 1, camera.height); ++v) {
    if (u0 < u1) std::memset(mask.ptr<uint8_t>(v) + u0, 0, static_cast<size_t>(u1 - u0));
  }
}

/// What the frame says of the pixels of one row of an instance's box, [u0, u1) (clipped to the
/// image by the caller) in row v: state 1 where the instance is the visible one, and wanted 1
/// where another object hides it (a trace of the instance alone decides). `instance_ids` is the
/// frame's instance map (instance + 1 = this instance); without extra geometry a pixel that
/// shows no instance hits nothing, with it `frame_hits` tells.
void classify_row(const uint32_t* instance_ids, const RayHit* frame_hits, bool extras, uint32_t id,
                  int count, uint8_t* state, uint8_t* wanted) {
  if (!extras) {
    for (int k = 0; k < count; ++k) {
      const uint32_t seen = instance_ids[k];
      state[k] = seen == id ? 1 : 0;
      wanted[k] = seen != id && seen != 0 ? 1 : 0;
    }
    return;
  }
  // Hidden behind another instance or extra geometry, or not there at all. A ray that hits
  // nothing in the whole frame cannot hit this instance either.
  for (int k = 0; k < count; ++k) {
    const RayHit& first = frame_hits[k];
    state[k] = first.instance == static_cast<int32_t>(id - 1) ? 1 : 0;
    wanted[k] = first.instance != static_cast<int32_t>(id - 1) && first.hit() ? 1 : 0;
  }
}

/// The amodal silhouette of instance `instance` (`alone`: a scene of it alone) within `rect`,
/// into `result` (as the last call left it, or new); `state`, `wanted` and `hit` are working
/// buffers (any contents). `instance_ids` and `frame_hits` are the frame's (label maps and
/// primary hits), `extras` whether it has extra geometry.
void amodal_silhouette(const FrameScene& alone, const Intrinsics& camera,
                       const std::vector<uint32_t>& instance_ids,
                       const std::vector<RayHit>& frame_hits, bool extras, int instance,
                       const PixelRect& rect, TraceMode mode, std::vector<uint8_t>& state,
                       std::vector<uint8_t>& wanted, std::vector<uint8_t>& hit,
                       AmodalSilhouette& result) {
  clear_silhouette(camera, result);
  result.px_count_all = 0;
  result.bbox_obj = {-1, -1, -1, -1};
  if (rect.empty()) return;
  const int w = rect.width();
  const size_t count = static_cast<size_t>(w) * rect.height();
  // state 1: known inside (visible in the frame); wanted: to trace against the instance alone
  // (every pixel outside the image, in the enlarged canvas).
  state.resize(count);
  wanted.resize(count);
  hit.resize(count);
  // The columns of the box inside the image: [in0, in1) (empty when none).
  const int in0 = std::clamp(rect.u0, 0, camera.width), in1 = std::clamp(rect.u1, 0, camera.width);
  const uint32_t id = static_cast<uint32_t>(instance) + 1;
  for (int v = rect.v0; v < rect.v1; ++v) {
    const size_t local = static_cast<size_t>(v - rect.v0) * w;
    std::memset(state.data() + local, 0, static_cast<size_t>(w));
    std::memset(wanted.data() + local, 1, static_cast<size_t>(w));
    if (v < 0 || v >= camera.height || in0 >= in1) continue;
    const size_t row = static_cast<size_t>(v) * camera.width;
    classify_row(instance_ids.data() + row + in0, frame_hits.data() + row + in0, extras, id,
                 in1 - in0, state.data() + local + (in0 - rect.u0),
                 wanted.data() + local + (in0 - rect.u0));
  }
  alone.trace_any(camera, rect, hit.data(), wanted.data(), mode);
  int u_min = INT32_MAX, v_min = INT32_MAX, u_max = INT32_MIN, v_max = INT32_MIN;
  for (int v = rect.v0; v < rect.v1; ++v) {
    const size_t local = static_cast<size_t>(v - rect.v0) * w;
    // inside (0 or 1) = known inside, or wanted and hit, into state.
    uint8_t* inside = state.data() + local;
    const uint8_t* traced = wanted.data() + local;
    const uint8_t* any = hit.data() + local;
    int row_count = 0;
    for (int k = 0; k < w; ++k) {
      inside[k] = static_cast<uint8_t>(inside[k] | (traced[k] & any[k]));
      row_count += inside[k];
    }
    if (row_count == 0) continue;
    int first = 0, last = w - 1;
    while (!inside[first]) ++first;
    while (!inside[last]) --last;
    result.px_count_all += row_count;
    u_min = std::min(u_min, rect.u0 + first);
    u_max = std::max(u_max, rect.u0 + last);
    v_min = std::min(v_min, v);
    v_max = std::max(v_max, v);
    if (v < 0 || v >= camera.height) continue;
    uint8_t* mask = result.mask.ptr<uint8_t>(v);
    // Between the first and the last inside pixel: 255 inside, 0 (as it is) elsewhere.
    const int from = std::max(rect.u0 + first, in0), to = std::min(rect.u0 + last + 1, in1);
    for (int u = from; u < to; ++u) {
      mask[u] = static_cast<uint8_t>(0 - inside[u - rect.u0]);
    }
  }
  if (result.px_count_all > 0) result.bbox_obj = {u_min, v_min, u_max - u_min, v_max - v_min};
}

}  // namespace

std::vector<RayHit> LabelRenderer::trace_primary(const Intrinsics& camera,
                                                 const std::vector<GtInstance>& instances,
                                                 TraceMode mode,
                                                 const std::vector<ExtraInstance>& extras) const {
  const FrameScene scene = frame_scene(instances, extras);
  std::vector<RayHit> hits(static_cast<size_t>(camera.width) * camera.height);
  scene.trace(camera, {0, 0, camera.width, camera.height}, hits.data(), nullptr, mode);
  return hits;
}

RenderedFrame LabelRenderer::render(const Intrinsics& camera,
                                    const std::vector<GtInstance>& instances,
                                    const LabelPassOptions& options,
                                    const std::vector<ExtraInstance>& extras) const {
  RenderedFrame frame;
  render_into(camera, instances, options, extras, frame);
  return frame;
}

void LabelRenderer::render_into(const Intrinsics& camera, const std::vector<GtInstance>& instances,
                                const LabelPassOptions& options,
                                const std::vector<ExtraInstance>& extras,
                                RenderedFrame& frame) const {
  if (camera.width <= 0 || camera.height <= 0) {
    throw_input_error("camera", "width, height", "positive image size",
                      std::to_string(camera.width) + " x " + std::to_string(camera.height));
  }
  const std::vector<MeshInstance> meshes = mesh_instances(instances, extras);
  std::vector<const ObjectModel*> models;
  std::vector<const ModelInfo*> boxes;
  for (const GtInstance& instance : instances) {
    models.push_back(&db_.at(instance.obj_id));
    boxes.push_back(&mesh_box_of_obj_.at(instance.obj_id));
  }
  std::unique_ptr<Scratch> scratch = scratch_->take();

  // Primary rays only where something can be hit; the rest is background.
  const PixelRect image{0, 0, camera.width, camera.height};
  mark_blocks(camera, boxes, instances, !extras.empty(), scratch->blocks);
  if (options.only_blocks) {
    RDPN_CHECK(!options.amodal) << "only_blocks with amodal silhouettes";
    RDPN_CHECK(options.only_blocks->size() == scratch->blocks.size())
        << "only_blocks holds " << options.only_blocks->size() << " blocks, the image "
        << scratch->blocks.size();
    for (size_t i = 0; i < scratch->blocks.size(); ++i) {
      scratch->blocks[i] = scratch->blocks[i] && (*options.only_blocks)[i];
    }
  }
  const size_t pixels = static_cast<size_t>(camera.width) * camera.height;
  if (frame.hits.size() != pixels) {
    frame.extent.clear();  // the hits were of another image: clear everything
    frame.hits.resize(pixels);
  }
  {
    const FrameScene scene(caster_, meshes);
    scene.trace_blocks(camera, image, frame.hits.data(), scratch->blocks.data(),
                       options.trace_mode);
  }
  // What is background already: outside the last pass's extent, when the maps are the same size.
  LabelExtent previous;
  if (frame.labels.has_size(camera.width, camera.height) &&
      frame.extent.begin.size() == static_cast<size_t>(camera.height)) {
    previous = std::move(frame.extent);
  }
  frame.extent.clear();
  if (!frame.labels.has_size(camera.width, camera.height)) {
    frame.labels.resize(camera.width, camera.height);
  }
  const int per_row = trace_blocks_per_row(image);
  tbb::parallel_for(tbb::blocked_range<int>(0, camera.height, 16),
                    [&](const tbb::blocked_range<int>& rows) {
                      fill_label_rows(models, scratch->blocks.data(), per_row, previous,
                                      rows.begin(), rows.end(), frame.hits, frame.labels);
                    });
  blocks_extent(scratch->blocks.data(), per_row, camera.width, camera.height, frame.extent);

  if (!options.amodal) frame.amodal.clear();
  if (options.amodal) {
    const PixelRect canvas = bop_canvas(camera);
    frame.amodal.resize(instances.size());  // the masks of earlier frames are reused
    for (size_t i = 0; i < instances.size(); ++i) {
      const FrameScene alone(caster_, meshes, static_cast<int>(i));
      const PixelRect rect =
          projected_box(camera, models[i]->info, instances[i].cam_from_obj, canvas);
      amodal_silhouette(alone, camera, frame.labels.instance, frame.hits, !extras.empty(),
                        static_cast<int>(i), rect, options.trace_mode, scratch->state,
                        scratch->wanted, scratch->hit, frame.amodal[i]);
    }
  }
  // Boxes on the enlarged canvas can be 9 images large: such buffers are not kept.
  constexpr size_t kKeep = size_t{1} << 20;
  if (scratch->state.capacity() > kKeep) {
    std::vector<uint8_t>().swap(scratch->hit);
    std::vector<uint8_t>().swap(scratch->state);
    std::vector<uint8_t>().swap(scratch->wanted);
  }
  scratch_->give(std::move(scratch));
}

}  // namespace rdpn
