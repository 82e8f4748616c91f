// The label checks (label_checks.h): each stored file of an image against its own anchors,
// poses and depth, the masks, scene_gt_info, the labels rendered at the GT poses, the camera,
// and the anchors of every model.
//
// Squared anchor distances are compared with AnchorSet's exact tie rule, so this file, like
// anchors.cc, is compiled without floating-point contraction.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC optimize("fp-contract=off")
#elif defined(__clang__)
#pragma clang fp contract(off)
#endif

#include "render/verify/label_checks.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <sstream>

#include "render/geometry/anchors.h"
#include "render/raycast/gt_info.h"
#include "render/util/error.h"
#include "render/verify/format_value.h"

namespace rdpn {

std::vector<CheckRow> empty_check_rows(const VerifyOptions& o) {
  std::vector<CheckRow> rows(kRowCount);
  auto set = [&](VerifyRow row, const char* name, const char* unit, const char* error_unit,
                 std::string threshold) {
    rows[row].name = name;
    rows[row].unit = unit;
    rows[row].error_unit = error_unit;
    rows[row].threshold = std::move(threshold);
  };
  const std::string mm = " mm";
  set(kDecoding, "1 decoding: anchor[region-1] + residual = obj", "instances", "mm",
      format_value(o.decode_tol_mm) + mm);
  set(kRegion, "2 region = nearest anchor of obj (ties equal)", "instances", "mm", "0 mm");
  set(kGeometryLabelDepth, "3a geometry: R obj + t = backproject(label depth)", "instances", "mm",
      format_value(o.geometry_tol_mm) + mm);
  set(kGeometryPngDepth, "3b geometry: z of R obj + t = PNG depth", "instances", "mm",
      "scale/2 + " + format_value(o.depth_png_extra_mm) + " mm + " + format_value(o.depth_png_rel) +
          " z");
  set(kMaskVisibRule,
      o.visibility == VisibilityMode::kBop19
          ? "4a masks: mask_visib = bop19 against the rendered or PNG depth"
          : "4a masks: mask_visib = instance-id partition",
      "instances", "px", "0 px");
  set(kMaskVisibInside, "4b masks: mask_visib inside mask", "instances", "px", "0 px");
  set(kMaskAmodal, "4c masks: mask = rendered amodal silhouette", "instances", "px", "0 px");
  set(kGtInfo, "5 scene_gt_info = recomputed at GT poses", "instances", "px",
      "exact; visib_fract " + format_value(o.visib_fract_tol));
  set(kRenderedInstance, "6a labels: instance map = rendered at GT poses", "images", "px", "0 px");
  set(kRenderedLabels, "6b labels: region, obj, residual, depth = rendered", "instances", "mm",
      "region exact; " + format_value(o.labels_tol_mm) + mm);
  set(kAnchorVertex, "7a anchors: each anchor is a model vertex", "objects", "mm",
      format_value(o.anchor_vertex_tol_mm) + mm);
  set(kAnchorCount, "7b anchors: K consistent over objects", "objects", "anchors", "0");
  set(kAnchorSampling, "7c anchors: farthest point sampling of the model", "objects", "anchors",
      "0");
  set(kCameraIntrinsics, "8a camera: fx, fy, principal point, depth_scale", "images", "",
      "f in [" + format_value(o.focal_min_px) + ", " + format_value(o.focal_max_px) +
          "], pp in image, scale > 0");
  set(kDepthScale, "8b depth scale: median PNG depth / rendered", "images", "rel",
      format_value(o.median_depth_rel_tol));
  return rows;
}

void merge_tallies(const Tallies& from, std::vector<CheckRow>& rows, int max_examples) {
  for (size_t r = 0; r < rows.size(); ++r) {
    CheckRow& row = rows[r];
    row.checked += from[r].checked;
    row.failures += from[r].failures;
    row.worst = std::max(row.worst, from[r].worst);
    for (const std::string& example : from[r].examples) {
      if (static_cast<int>(row.examples.size()) < max_examples) row.examples.push_back(example);
    }
  }
}

namespace {

std::string image_name(const VerifyFrame& f) {
  return "scene " + std::to_string(f.scene_id) + " im " + std::to_string(f.im_id);
}

std::string instance_name(const VerifyFrame& f, size_t gt_id) {
  return image_name(f) + " gt " + std::to_string(gt_id) + " (obj " +
         std::to_string(f.gt[gt_id].obj_id) + ")";
}

float squared_distance(const Eigen::Vector3f& p, const Eigen::Vector3f& a) {
  const float dx = p.x() - a.x();
  const float dy = p.y() - a.y();
  const float dz = p.z() - a.z();
  return (dx * dx + dy * dy) + dz * dz;  // AnchorSet's formula, evaluation order included
}

/// Counts of one instance over its pixels for one check.
struct PixelStats {
  int64_t pixels = 0;
  int64_t bad = 0;
  double worst = 0;
  void add(bool is_bad, double error) {
    ++pixels;
    if (is_bad) ++bad;
    worst = std::max(worst, error);
  }
  std::string describe(const char* what, const char* unit) const {
    std::ostringstream out;
    out << bad << " of " << pixels << " pixels " << what << ", worst " << format_value(worst) << " "
        << unit;
    return out.str();
  }
};

// Checks 1, 2, 3a, 3b: the stored label file against its own anchors, poses and depth.
void check_stored_labels(const VerifyFrame& f, const ObjectDb& db, const VerifyOptions& o,
                         Tallies& t) {
  const size_t n_gt = f.gt.size();
  const LabelImage& s = f.stored;
  const Intrinsics& k = f.camera.intrinsics;
  std::vector<PixelStats> decode(n_gt), region(n_gt), geometry(n_gt), png(n_gt);
  std::vector<const ObjectModel*> models;
  for (const GtInstance& g : f.gt) models.push_back(&db.at(g.obj_id));
  const double scale = f.camera.depth_scale;
  const double infinity = std::numeric_limits<double>::infinity();
  for (int v = 0; v < s.height; ++v) {
    for (int u = 0; u < s.width; ++u) {
      const size_t i = static_cast<size_t>(v) * s.width + u;
      const uint32_t id = s.instance[i];
      if (id == 0 || id > n_gt) continue;  // out-of-range ids are counted by check 6a
      const size_t g = id - 1;
      const ObjectModel& model = *models[g];
      const Eigen::Vector3f obj(s.obj_x[i], s.obj_y[i], s.obj_z[i]);
      const Eigen::Vector3f res(s.res_x[i], s.res_y[i], s.res_z[i]);
      const int k_anchors = model.anchors.size();
      const uint32_t r = s.region[i];
      if (r < 1 || static_cast<int>(r) > k_anchors) {
        decode[g].add(true, infinity);
        region[g].add(true, infinity);
      } else {
        const Eigen::Vector3f& anchor = model.anchors[static_cast<int>(r) - 1];
        const double decode_error =
            (anchor.cast<double>() + res.cast<double>() - obj.cast<double>()).norm();
        decode[g].add(!(decode_error <= o.decode_tol_mm), decode_error);
        const int nearest = model.anchors.nearest(obj);
        const float d_stored = squared_distance(obj, anchor);
        const float d_nearest = squared_distance(obj, model.anchors[nearest]);
        const bool ok = static_cast<int>(r) - 1 == nearest || d_stored == d_nearest;
        region[g].add(!ok, ok ? 0.0 : std::sqrt(double(d_stored)) - std::sqrt(double(d_nearest)));
      }
      const Eigen::Vector3d cam = f.gt[g].cam_from_obj.apply(obj.cast<double>());
      const double geometry_error = (cam - k.back_project(u, v, s.depth_mm[i])).norm();
      geometry[g].add(!(geometry_error <= o.geometry_tol_mm), geometry_error);
      const double z_png = f.depth_png_mm[i];
      if (z_png > 0) {
        const double tolerance = scale / 2 + o.depth_png_extra_mm + o.depth_png_rel * z_png;
        const double dz = std::abs(cam.z() - z_png);
        png[g].add(!(dz <= tolerance), dz);
      }
    }
  }
  for (size_t g = 0; g < n_gt; ++g) {
    const std::string who = instance_name(f, g) + ": ";
    const int m = o.max_examples;
    if (decode[g].pixels) {
      t[kDecoding].item(decode[g].bad > 0, decode[g].worst,
                        who + decode[g].describe("decode off", "mm"), m);
      t[kRegion].item(region[g].bad > 0, region[g].worst,
                      who + region[g].describe("not the nearest anchor", "mm"), m);
      t[kGeometryLabelDepth].item(geometry[g].bad > 0, geometry[g].worst,
                                  who + geometry[g].describe("off the depth ray", "mm"), m);
    }
    if (png[g].pixels) {
      t[kGeometryPngDepth].item(png[g].bad > 0, png[g].worst,
                                who + png[g].describe("off the PNG depth", "mm") +
                                    " (depth_scale " + format_value(scale) + ")",
                                m);
    }
  }
}

// Check 4: mask_visib = the visibility rule, inside mask; mask = amodal silhouette.
void check_masks(const VerifyFrame& f, const VerifyOptions& o, Tallies& t) {
  const int width = f.stored.width, height = f.stored.height;
  const size_t n_gt = f.gt.size();
  std::vector<int64_t> visib_vs_rule(n_gt, 0), outside(n_gt, 0), amodal(n_gt, 0);
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      for (size_t g = 0; g < n_gt; ++g) {
        const bool visib = f.mask_visib[g].at<uint8_t>(v, u) != 0;
        const bool full = f.mask[g].at<uint8_t>(v, u) != 0;
        if (visib != (f.bop_visib[g].at<uint8_t>(v, u) != 0)) ++visib_vs_rule[g];
        if (visib && !full) ++outside[g];
        if (full != (f.bop_amodal[g].mask.at<uint8_t>(v, u) != 0)) ++amodal[g];
      }
    }
  }
  const int m = o.max_examples;
  const std::string rule = o.visibility == VisibilityMode::kBop19
                               ? std::string("bop19 against the ") + f.visib_depth
                               : std::string("the instance-id partition");
  for (size_t g = 0; g < n_gt; ++g) {
    const std::string who = instance_name(f, g) + ": ";
    t[kMaskVisibRule].item(
        visib_vs_rule[g] > 0, double(visib_vs_rule[g]),
        who + std::to_string(visib_vs_rule[g]) + " pixels where mask_visib and " + rule + " differ",
        m);
    t[kMaskVisibInside].item(outside[g] > 0, double(outside[g]),
                             who + std::to_string(outside[g]) + " mask_visib pixels outside mask",
                             m);
    t[kMaskAmodal].item(amodal[g] > 0, double(amodal[g]),
                        who + std::to_string(amodal[g]) +
                            " pixels where mask and the silhouette rendered at the GT pose differ",
                        m);
  }
}

std::string box_text(const std::array<int, 4>& b) {
  return "[" + std::to_string(b[0]) + ", " + std::to_string(b[1]) + ", " + std::to_string(b[2]) +
         ", " + std::to_string(b[3]) + "]";
}

// Check 5: scene_gt_info recomputed from the rendering at the GT poses.
void check_gt_info(const VerifyFrame& f, const VerifyOptions& o, Tallies& t) {
  const std::vector<GtInfo> expected = compute_gt_info(
      f.bop_amodal, f.bop_visib, f.depth_png_mm, f.rendered.labels.width, f.rendered.labels.height);
  const int m = o.max_examples;
  for (size_t g = 0; g < f.gt.size(); ++g) {
    const std::string who = instance_name(f, g) + ": ";
    if (!f.has_gt_info || g >= f.gt_info.size()) {
      t[kGtInfo].item(true, std::numeric_limits<double>::infinity(),
                      who + "missing in scene_gt_info.json", m);
      continue;
    }
    const GtInfo& a = f.gt_info[g];
    const GtInfo& e = expected[g];
    std::string found;
    double worst = 0;
    auto count = [&](const char* name, int stored, int computed) {
      worst = std::max(worst, double(std::abs(stored - computed)));
      if (stored != computed) {
        found += std::string(found.empty() ? "" : ", ") + name + " " + std::to_string(stored) +
                 " (recomputed " + std::to_string(computed) + ")";
      }
    };
    auto box = [&](const char* name, const std::array<int, 4>& stored,
                   const std::array<int, 4>& computed) {
      for (int c = 0; c < 4; ++c)
        worst = std::max(worst, double(std::abs(stored[c] - computed[c])));
      if (stored != computed) {
        found += std::string(found.empty() ? "" : ", ") + name + " " + box_text(stored) +
                 " (recomputed " + box_text(computed) + ")";
      }
    };
    count("px_count_all", a.px_count_all, e.px_count_all);
    count("px_count_valid", a.px_count_valid, e.px_count_valid);
    count("px_count_visib", a.px_count_visib, e.px_count_visib);
    box("bbox_obj", a.bbox_obj, e.bbox_obj);
    box("bbox_visib", a.bbox_visib, e.bbox_visib);
    if (!(std::abs(a.visib_fract - e.visib_fract) <= o.visib_fract_tol)) {
      found += std::string(found.empty() ? "" : ", ") + "visib_fract " +
               format_value(a.visib_fract) + " (recomputed " + format_value(e.visib_fract) + ")";
    }
    t[kGtInfo].item(!found.empty(), worst, who + found, m);
  }
  if (f.has_gt_info && f.gt_info.size() > f.gt.size()) {
    t[kGtInfo].item(true, std::numeric_limits<double>::infinity(),
                    image_name(f) + ": scene_gt_info.json has " + std::to_string(f.gt_info.size()) +
                        " entries for " + std::to_string(f.gt.size()) + " instances",
                    m);
  }
}

// Check 6: the stored labels against the labels rendered at the GT poses.
void check_rendered(const VerifyFrame& f, const ObjectDb& db, const VerifyOptions& o, Tallies& t) {
  const LabelImage& s = f.stored;
  const LabelImage& r = f.rendered.labels;
  const size_t n_gt = f.gt.size();
  std::vector<const AnchorSet*> anchors;
  for (const GtInstance& g : f.gt) anchors.push_back(&db.at(g.obj_id).anchors);
  int64_t differ = 0;
  int first_u = -1, first_v = -1;
  std::vector<PixelStats> stats(n_gt);
  std::vector<int64_t> region_differ(n_gt, 0);
  for (int v = 0; v < s.height; ++v) {
    for (int u = 0; u < s.width; ++u) {
      const size_t i = static_cast<size_t>(v) * s.width + u;
      const uint32_t id = s.instance[i];
      if (id != f.reference_instance[i]) {
        if (differ++ == 0) first_u = u, first_v = v;
        continue;
      }
      if (id == 0) continue;
      const size_t g = id - 1;
      // A stored region that ties with the rendered one (same anchor distance) is as good.
      bool region_ok = s.region[i] == r.region[i];
      if (!region_ok && s.region[i] >= 1 && static_cast<int>(s.region[i]) <= anchors[g]->size()) {
        const Eigen::Vector3f obj(r.obj_x[i], r.obj_y[i], r.obj_z[i]);
        region_ok = squared_distance(obj, (*anchors[g])[static_cast<int>(s.region[i]) - 1]) ==
                    squared_distance(obj, (*anchors[g])[static_cast<int>(r.region[i]) - 1]);
      }
      if (!region_ok) ++region_differ[g];
      const double error =
          std::max({std::sqrt(double(squared_distance({s.obj_x[i], s.obj_y[i], s.obj_z[i]},
                                                      {r.obj_x[i], r.obj_y[i], r.obj_z[i]}))),
                    std::sqrt(double(squared_distance({s.res_x[i], s.res_y[i], s.res_z[i]},
                                                      {r.res_x[i], r.res_y[i], r.res_z[i]}))),
                    double(std::abs(s.depth_mm[i] - r.depth_mm[i]))});
      stats[g].add(!region_ok || !(error <= o.labels_tol_mm), error);
    }
  }
  const int m = o.max_examples;
  std::string what = image_name(f) + ": " + std::to_string(differ) + " pixels";
  if (differ > 0) {
    const size_t i = static_cast<size_t>(first_v) * s.width + first_u;
    what += ", first at (" + std::to_string(first_u) + ", " + std::to_string(first_v) +
            "): stored instance " + std::to_string(s.instance[i]) + ", rendered " +
            std::to_string(f.reference_instance[i]);
  }
  t[kRenderedInstance].item(differ > 0, double(differ), what, m);
  for (size_t g = 0; g < n_gt; ++g) {
    if (!stats[g].pixels) continue;
    t[kRenderedLabels].item(stats[g].bad > 0, stats[g].worst,
                            instance_name(f, g) + ": " +
                                stats[g].describe("differ from the rendering", "mm") + " (" +
                                std::to_string(region_differ[g]) + " regions differ)",
                            m);
  }
}

double median(std::vector<float> values) {
  const size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + mid, values.end());
  return values[mid];
}

// Check 8: camera plausibility and the depth scale against the rendered depth.
void check_camera(const VerifyFrame& f, const VerifyOptions& o, Tallies& t) {
  const Intrinsics& k = f.camera.intrinsics;
  std::string found;
  auto add = [&](const std::string& text) { found += (found.empty() ? "" : ", ") + text; };
  for (const auto& [name, value] : {std::pair{"fx", k.fx}, std::pair{"fy", k.fy}}) {
    if (!(value >= o.focal_min_px && value <= o.focal_max_px)) {
      add(std::string(name) + " " + format_value(value) + " px");
    }
  }
  if (!(k.cx >= 0 && k.cx <= k.width && k.cy >= 0 && k.cy <= k.height)) {
    add("principal point (" + format_value(k.cx) + ", " + format_value(k.cy) + ") outside the " +
        std::to_string(k.width) + " x " + std::to_string(k.height) + " image");
  }
  if (!(f.camera.depth_scale > 0) || !std::isfinite(f.camera.depth_scale)) {
    add("depth_scale " + format_value(f.camera.depth_scale));
  }
  const int m = o.max_examples;
  t[kCameraIntrinsics].item(!found.empty(), 0, image_name(f) + ": " + found, m);

  std::vector<float> png, rendered;
  int64_t labelled = 0;
  for (size_t i = 0; i < f.reference_instance.size(); ++i) {
    if (f.reference_instance[i] == 0) continue;
    ++labelled;
    if (f.depth_png_mm[i] <= 0) continue;
    png.push_back(f.depth_png_mm[i]);
    rendered.push_back(f.rendered.labels.depth_mm[i]);
  }
  if (labelled == 0) return;
  if (png.empty()) {
    t[kDepthScale].item(
        true, std::numeric_limits<double>::infinity(),
        image_name(f) + ": no PNG depth at any of " + std::to_string(labelled) + " object pixels",
        m);
    return;
  }
  const double png_median = median(std::move(png));
  const double rendered_median = median(std::move(rendered));
  const double ratio = png_median / rendered_median;
  const double error = std::abs(ratio - 1);
  t[kDepthScale].item(!(error <= o.median_depth_rel_tol), error,
                      image_name(f) + ": median PNG depth " + format_value(png_median) +
                          " mm vs rendered " + format_value(rendered_median) + " mm (ratio " +
                          format_value(ratio) + "; depth_scale " +
                          format_value(f.camera.depth_scale) + ")",
                      m);
}

}  // namespace

Tallies check_frame(const VerifyFrame& f, const ObjectDb& db, const VerifyOptions& o) {
  Tallies t;
  check_stored_labels(f, db, o, t);
  check_masks(f, o, t);
  check_gt_info(f, o, t);
  check_rendered(f, db, o, t);
  check_camera(f, o, t);
  return t;
}

// Check 7: the anchors of every object against its model.
void check_anchors(const ObjectDb& db, const VerifyOptions& o, std::vector<CheckRow>& rows) {
  Tallies t;
  const int m = o.max_examples;
  const int k_first = db.objects().empty() ? 0 : db.objects().begin()->second.anchors.size();
  for (const auto& [obj_id, model] : db.objects()) {
    const std::string who = "obj " + std::to_string(obj_id) + ": ";
    const std::vector<Eigen::Vector3f>& anchors = model.anchors.anchors_mm();
    const std::vector<Eigen::Vector3f>& vertices = model.mesh.vertices_mm;
    double worst = 0;
    int off = 0, first_off = -1;
    for (size_t a = 0; a < anchors.size(); ++a) {
      float best = std::numeric_limits<float>::infinity();
      for (const Eigen::Vector3f& vertex : vertices) {
        best = std::min(best, squared_distance(anchors[a], vertex));
      }
      const double distance = std::sqrt(double(best));
      worst = std::max(worst, distance);
      if (!(distance <= o.anchor_vertex_tol_mm)) {
        if (off++ == 0) first_off = static_cast<int>(a);
      }
    }
    t[kAnchorVertex].item(off > 0, worst,
                          who + std::to_string(off) + " of " + std::to_string(anchors.size()) +
                              " anchors are not vertices of the model (first: anchor " +
                              std::to_string(first_off) + "), worst " + format_value(worst) +
                              " mm from one",
                          m);
    const int k = model.anchors.size();
    t[kAnchorCount].item(k != k_first || k < 1, std::abs(k - k_first),
                         who + std::to_string(k) + " anchors, obj " +
                             std::to_string(db.objects().begin()->first) + " has " +
                             std::to_string(k_first),
                         m);
    // The design's anchors: FPS from the vertex farthest from the vertex bbox centre (the
    // centre ObjectDb::load uses).
    std::string found;
    int differ = 0;
    try {
      Eigen::Vector3f lo = vertices.front(), hi = vertices.front();
      for (const Eigen::Vector3f& vertex : vertices) {
        lo = lo.cwiseMin(vertex);
        hi = hi.cwiseMax(vertex);
      }
      const Eigen::Vector3f centre = (0.5 * (lo.cast<double>() + hi.cast<double>())).cast<float>();
      const std::vector<Eigen::Vector3f> fps = farthest_point_anchors(vertices, centre, k);
      int first = -1;
      for (int a = 0; a < k; ++a) {
        if (!(std::sqrt(double(squared_distance(fps[a], anchors[a]))) <= o.anchor_vertex_tol_mm)) {
          if (differ++ == 0) first = a;
        }
      }
      found = std::to_string(differ) + " of " + std::to_string(k) +
              " anchors differ from farthest point sampling (first: anchor " +
              std::to_string(first) + ")";
    } catch (const Error& error) {
      differ = k;
      found = std::string("farthest point sampling fails: ") + error.what();
    }
    t[kAnchorSampling].item(differ > 0, differ, who + found, m);
  }
  merge_tallies(t, rows, o.max_examples);
}

}  // namespace rdpn
