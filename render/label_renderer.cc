#include "render/label_renderer.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "render/error.h"

namespace rdpn {

LabelRenderer::LabelRenderer(const ObjectDb& db) : db_(db) {
  for (const auto& [obj_id, model] : db.objects()) {
    mesh_of_obj_[obj_id] = caster_.add_mesh(model.mesh);
  }
}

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

// Fills the label maps of the pixels in rows [v_begin, v_end) from their primary hits.
// models[i] is the model of instance i.
void fill_label_rows(const std::vector<const ObjectModel*>& models, const std::vector<RayHit>& hits,
                     int v_begin, int v_end, LabelImage& labels) {
  for (int v = v_begin; v < v_end; ++v) {
    for (int u = 0; u < labels.width; ++u) {
      const size_t index = static_cast<size_t>(v) * labels.width + u;
      const RayHit& hit = hits[index];
      if (!hit.hit()) continue;
      labels.depth_mm[index] = hit.depth_mm;
      if (hit.instance >= static_cast<int>(models.size())) continue;  // extra geometry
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
}

AmodalSilhouette amodal_silhouette(const FrameScene& alone, const Intrinsics& camera,
                                   const std::vector<RayHit>& frame_hits, int instance,
                                   const PixelRect& rect, TraceMode mode) {
  AmodalSilhouette result;
  result.mask = cv::Mat::zeros(camera.height, camera.width, CV_8U);
  if (rect.empty()) return result;
  const size_t count = static_cast<size_t>(rect.width()) * rect.height();
  // state 1: known inside (visible in the frame); wanted: to trace against the instance alone.
  std::vector<uint8_t> state(count, 0);
  std::vector<uint8_t> wanted(count, 0);
  for (int v = rect.v0; v < rect.v1; ++v) {
    for (int u = rect.u0; u < rect.u1; ++u) {
      const size_t local = static_cast<size_t>(v - rect.v0) * rect.width() + (u - rect.u0);
      const bool in_image = u >= 0 && v >= 0 && u < camera.width && v < camera.height;
      if (!in_image) {
        wanted[local] = 1;
        continue;
      }
      const RayHit& hit = frame_hits[static_cast<size_t>(v) * camera.width + u];
      if (hit.instance == instance) {
        state[local] = 1;
      } else if (hit.hit()) {
        wanted[local] = 1;  // hidden behind another instance, or not there at all
      }
      // A ray that hits nothing in the whole frame cannot hit this instance either.
    }
  }
  std::vector<RayHit> hits(count);
  alone.trace(camera, rect, hits.data(), wanted.data(), mode);
  int u_min = INT32_MAX, v_min = INT32_MAX, u_max = INT32_MIN, v_max = INT32_MIN;
  for (int v = rect.v0; v < rect.v1; ++v) {
    for (int u = rect.u0; u < rect.u1; ++u) {
      const size_t local = static_cast<size_t>(v - rect.v0) * rect.width() + (u - rect.u0);
      const bool inside = state[local] == 1 || (wanted[local] && hits[local].hit());
      if (!inside) continue;
      ++result.px_count_all;
      u_min = std::min(u_min, u);
      v_min = std::min(v_min, v);
      u_max = std::max(u_max, u);
      v_max = std::max(v_max, v);
      if (u >= 0 && v >= 0 && u < camera.width && v < camera.height) {
        result.mask.at<uint8_t>(v, u) = 255;
      }
    }
  }
  if (result.px_count_all > 0) result.bbox_obj = {u_min, v_min, u_max - u_min, v_max - v_min};
  return result;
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
  if (camera.width <= 0 || camera.height <= 0) {
    throw_input_error("camera", "width, height", "positive image size",
                      std::to_string(camera.width) + " x " + std::to_string(camera.height));
  }
  const std::vector<MeshInstance> meshes = mesh_instances(instances, extras);
  RenderedFrame frame;
  frame.hits = trace_primary(camera, instances, options.trace_mode, extras);
  frame.labels.resize(camera.width, camera.height);

  std::vector<const ObjectModel*> models;
  for (const GtInstance& instance : instances) models.push_back(&db_.at(instance.obj_id));
  tbb::parallel_for(tbb::blocked_range<int>(0, camera.height, 16),
                    [&](const tbb::blocked_range<int>& rows) {
                      fill_label_rows(models, frame.hits, rows.begin(), rows.end(), frame.labels);
                    });

  if (options.amodal) {
    const PixelRect canvas = bop_canvas(camera);
    frame.amodal.resize(instances.size());
    for (size_t i = 0; i < instances.size(); ++i) {
      const FrameScene alone(caster_, meshes, static_cast<int>(i));
      const PixelRect rect =
          projected_box(camera, models[i]->info, instances[i].cam_from_obj, canvas);
      frame.amodal[i] = amodal_silhouette(alone, camera, frame.hits, static_cast<int>(i), rect,
                                          options.trace_mode);
    }
  }
  return frame;
}

}  // namespace rdpn
