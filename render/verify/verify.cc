// Label verification (verify.h): loading a split, the per-image checks and the table.
//
// Squared anchor distances are compared with AnchorSet's exact tie rule, so this file, like
// anchors.cc, is compiled without floating-point contraction.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC optimize("fp-contract=off")
#elif defined(__clang__)
#pragma clang fp contract(off)
#endif

#include "render/verify/verify.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <optional>
#include <sstream>

#include "render/io/image_io.h"
#include "render/raycast/gt_info.h"
#include "render/util/error.h"

namespace rdpn {
namespace fs = std::filesystem;

namespace {

// The rows of the table, in this order.
enum Row {
  kDecoding,
  kRegion,
  kGeometryLabelDepth,
  kGeometryPngDepth,
  kMaskDisjoint,
  kMaskVisibLabels,
  kMaskVisibInside,
  kMaskAmodal,
  kGtInfo,
  kRenderedInstance,
  kRenderedLabels,
  kAnchorVertex,
  kAnchorCount,
  kAnchorSampling,
  kCameraIntrinsics,
  kDepthScale,
  kRowCount
};

std::string format_value(double value) {
  if (std::isinf(value)) return "inf";
  if (value == std::round(value) && std::abs(value) < 1e9) {
    return std::to_string(static_cast<long long>(value));
  }
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.4g", value);
  return buffer;
}

std::vector<CheckRow> empty_rows(const VerifyOptions& o) {
  std::vector<CheckRow> rows(kRowCount);
  auto set = [&](Row row, const char* name, const char* unit, const char* error_unit,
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
  set(kMaskDisjoint, "4a masks: mask_visib of a frame disjoint", "images", "px", "0 px");
  set(kMaskVisibLabels, "4b masks: mask_visib = label instance map", "instances", "px", "0 px");
  set(kMaskVisibInside, "4c masks: mask_visib inside mask", "instances", "px", "0 px");
  set(kMaskAmodal, "4d masks: mask = rendered amodal silhouette", "instances", "px", "0 px");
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

/// Per-image contributions to the rows; merged in image order, so output is deterministic.
struct Tally {
  int64_t checked = 0;
  int64_t failures = 0;
  double worst = 0;
  std::vector<std::string> examples;

  void item(bool failed, double error, const std::string& what, int max_examples) {
    ++checked;
    worst = std::max(worst, error);
    if (!failed) return;
    ++failures;
    if (static_cast<int>(examples.size()) < max_examples) examples.push_back(what);
  }
};
using Tallies = std::array<Tally, kRowCount>;

void merge(const Tallies& from, std::vector<CheckRow>& rows, int max_examples) {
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

// Check 4: mask_visib disjoint, equal to the label instance map, inside mask; mask = amodal.
void check_masks(const VerifyFrame& f, const VerifyOptions& o, Tallies& t) {
  const int width = f.stored.width, height = f.stored.height;
  const size_t n_gt = f.gt.size();
  int64_t overlap = 0;
  std::vector<int64_t> visib_vs_labels(n_gt, 0), outside(n_gt, 0), amodal(n_gt, 0);
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      const uint32_t id = f.stored.instance[static_cast<size_t>(v) * width + u];
      int covering = 0;
      for (size_t g = 0; g < n_gt; ++g) {
        const bool visib = f.mask_visib[g].at<uint8_t>(v, u) != 0;
        const bool full = f.mask[g].at<uint8_t>(v, u) != 0;
        covering += visib;
        if (visib != (id == g + 1)) ++visib_vs_labels[g];
        if (visib && !full) ++outside[g];
        if (full != (f.rendered.amodal[g].mask.at<uint8_t>(v, u) != 0)) ++amodal[g];
      }
      if (covering > 1) ++overlap;
    }
  }
  const int m = o.max_examples;
  t[kMaskDisjoint].item(
      overlap > 0, double(overlap),
      image_name(f) + ": " + std::to_string(overlap) + " pixels in more than one mask_visib", m);
  for (size_t g = 0; g < n_gt; ++g) {
    const std::string who = instance_name(f, g) + ": ";
    t[kMaskVisibLabels].item(visib_vs_labels[g] > 0, double(visib_vs_labels[g]),
                             who + std::to_string(visib_vs_labels[g]) +
                                 " pixels where mask_visib and the label instance map differ",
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
  // compute_gt_info reads only the instance map and the amodal silhouettes (cv::Mat: shared).
  RenderedFrame reference;
  reference.labels.width = f.rendered.labels.width;
  reference.labels.height = f.rendered.labels.height;
  reference.labels.instance = f.reference_instance;
  reference.amodal = f.rendered.amodal;
  const std::vector<GtInfo> expected = compute_gt_info(reference, f.depth_png_mm);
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
  merge(t, rows, o.max_examples);
}

}  // namespace

// --- DatasetVerifier ---------------------------------------------------------------------

struct DatasetVerifier::Scene {
  int scene_id = 0;
  ScenePaths paths;
  SceneGt gt;
  SceneCamera cameras;
  SceneGtInfo gt_info;
  bool has_gt_info = false;
};

bool VerifyResult::passed() const {
  return failures() == 0;
}

int64_t VerifyResult::failures() const {
  int64_t total = 0;
  for (const CheckRow& row : rows) total += row.failures;
  return total;
}

DatasetVerifier::~DatasetVerifier() = default;

DatasetVerifier::DatasetVerifier(VerifyOptions options) : options_(std::move(options)) {
  const VerifyOptions& o = options_;
  if (o.split.empty()) throw_input_error("verify", "split", "a split name", "empty");
  const fs::path models_dir = o.models_dir.empty() ? o.dataset_dir / "models" : o.models_dir;
  if (!fs::is_directory(models_dir)) {
    throw_input_error(models_dir.string(), "", "a BOP models folder (models_info.json, PLYs)",
                      "no such folder");
  }
  anchors_from_file_ = fs::exists(models_dir / "anchors.json");
  db_ = std::make_unique<ObjectDb>(ObjectDb::load(models_dir, o.default_anchors));
  renderer_ = std::make_unique<LabelRenderer>(*db_);

  const fs::path split_dir = o.dataset_dir / o.split;
  const fs::path camera_file = o.dataset_dir / "camera.json";
  std::optional<ImageCamera> dataset_camera;
  if (fs::exists(camera_file)) dataset_camera = read_camera_json(camera_file);
  for (const int scene_id : list_scene_ids(split_dir)) {
    if (scene_id < o.scene_first || scene_id > o.scene_last) continue;
    Scene scene;
    scene.scene_id = scene_id;
    scene.paths.dir = split_dir / zero_padded6(scene_id);
    scene.gt = read_scene_gt(scene.paths.scene_gt());
    int width = 0, height = 0;
    if (dataset_camera) {
      width = dataset_camera->intrinsics.width;
      height = dataset_camera->intrinsics.height;
    } else if (!scene.gt.empty()) {
      // No camera.json: the image size is that of the first depth image.
      const cv::Mat depth = read_image(scene.paths.depth(scene.gt.begin()->first));
      width = depth.cols;
      height = depth.rows;
    }
    scene.cameras = read_scene_camera(scene.paths.scene_camera(), width, height);
    for (const auto& [im_id, instances] : scene.gt) {
      if (!scene.cameras.count(im_id)) {
        throw_input_error(scene.paths.scene_camera().string(), "im_id " + std::to_string(im_id),
                          "an entry for every image of scene_gt.json", "missing");
      }
      for (size_t g = 0; g < instances.size(); ++g) {
        if (!db_->contains(instances[g].obj_id)) {
          throw_input_error(
              scene.paths.scene_gt().string(),
              "im_id " + std::to_string(im_id) + ", instance " + std::to_string(g) + ": obj_id",
              "an object of " + models_dir.string(), std::to_string(instances[g].obj_id));
        }
      }
    }
    scene.has_gt_info = fs::exists(scene.paths.scene_gt_info());
    if (scene.has_gt_info) scene.gt_info = read_scene_gt_info(scene.paths.scene_gt_info());
    scenes_.push_back(std::move(scene));
  }
  if (scenes_.empty()) {
    throw_input_error(split_dir.string(), "", "at least one scene folder (six digits)",
                      o.scene_first == 0 && o.scene_last == std::numeric_limits<int>::max()
                          ? "none"
                          : "none in scenes " + std::to_string(o.scene_first) + ":" +
                                std::to_string(o.scene_last));
  }
}

const DatasetVerifier::Scene& DatasetVerifier::scene(int scene_id) const {
  for (const Scene& s : scenes_) {
    if (s.scene_id == scene_id) return s;
  }
  throw_input_error(options_.dataset_dir.string(), "scene " + std::to_string(scene_id),
                    "a verified scene", "not in the selected scenes");
}

namespace {

cv::Mat read_mask(const fs::path& file, int width, int height) {
  cv::Mat mask = read_image(file);
  if (mask.type() != CV_8UC1 || mask.cols != width || mask.rows != height) {
    throw_input_error(
        file.string(), "",
        "a single-channel 8-bit mask of " + std::to_string(width) + " x " + std::to_string(height),
        std::to_string(mask.cols) + " x " + std::to_string(mask.rows) + ", " +
            std::to_string(mask.channels()) + " channel(s), depth " + std::to_string(mask.depth()));
  }
  return mask;
}

}  // namespace

VerifyFrame DatasetVerifier::load_frame(int scene_id, int im_id) const {
  const Scene& sc = scene(scene_id);
  const auto gt = sc.gt.find(im_id);
  if (gt == sc.gt.end()) {
    throw_input_error(sc.paths.scene_gt().string(), "im_id " + std::to_string(im_id),
                      "an image of the scene", "missing");
  }
  VerifyFrame f;
  f.scene_id = scene_id;
  f.im_id = im_id;
  f.camera = sc.cameras.at(im_id);
  f.gt = gt->second;
  const auto info = sc.gt_info.find(im_id);
  f.has_gt_info = info != sc.gt_info.end();
  if (f.has_gt_info) f.gt_info = info->second;
  const int width = f.camera.intrinsics.width, height = f.camera.intrinsics.height;
  f.stored = read_label_exr(sc.paths.labels(im_id), width, height);
  f.depth_png_mm = read_depth_mm(sc.paths.depth(im_id), f.camera.depth_scale, width, height);
  for (size_t g = 0; g < f.gt.size(); ++g) {
    f.mask.push_back(read_mask(sc.paths.mask(im_id, static_cast<int>(g)), width, height));
    f.mask_visib.push_back(
        read_mask(sc.paths.mask_visib(im_id, static_cast<int>(g)), width, height));
  }
  for (const char* ext : {".png", ".jpg"}) {
    if (fs::exists(sc.paths.rgb(im_id, ext))) {
      f.rgb = read_image(sc.paths.rgb(im_id, ext));
      break;
    }
  }
  f.rendered = renderer_->render(f.camera.intrinsics, f.gt);
  // Pixels the stored labels call background at a depth nearer than the rendered object are
  // hidden by geometry outside the ground truth (a floor, distractors).
  f.reference_instance = f.rendered.labels.instance;
  for (size_t i = 0; i < f.reference_instance.size(); ++i) {
    if (f.reference_instance[i] != 0 && f.stored.instance[i] == 0 && f.stored.depth_mm[i] > 0 &&
        f.stored.depth_mm[i] < f.rendered.labels.depth_mm[i] - options_.occluder_margin_mm) {
      f.reference_instance[i] = 0;
    }
  }
  std::vector<RayHit>().swap(f.rendered.hits);  // not needed by the checks: free 20 B a pixel
  return f;
}

VerifyResult DatasetVerifier::run() const {
  const auto start = std::chrono::steady_clock::now();
  VerifyResult result;
  result.rows = empty_rows(options_);
  result.scenes = static_cast<int>(scenes_.size());
  result.anchors_from_file = anchors_from_file_;
  if (!db_->objects().empty()) result.anchors_k = db_->objects().begin()->second.anchors.size();
  check_anchors(*db_, options_, result.rows);

  struct Item {
    int scene_id, im_id;
    Tallies tallies;
    int64_t instances = 0, labelled = 0;
    std::optional<std::string> error;
  };
  std::vector<Item> items;
  for (const Scene& s : scenes_) {
    for (const auto& entry : s.gt) items.push_back({s.scene_id, entry.first, {}, 0, 0, {}});
  }
  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, items.size(), 1), [&](const tbb::blocked_range<size_t>& range) {
        for (size_t i = range.begin(); i != range.end(); ++i) {
          Item& item = items[i];
          try {
            const VerifyFrame f = load_frame(item.scene_id, item.im_id);
            item.tallies = check_frame(f, *db_, options_);
            item.instances = static_cast<int64_t>(f.gt.size());
            item.labelled = std::count_if(f.stored.instance.begin(), f.stored.instance.end(),
                                          [](uint32_t id) { return id != 0; });
          } catch (const Error& error) {
            item.error = error.what();
          }
        }
      });
  for (const Item& item : items) {
    if (item.error) throw Error(*item.error);  // the first unusable image, in image order
    merge(item.tallies, result.rows, options_.max_examples);
    int failed = 0;
    for (const Tally& t : item.tallies) failed += t.failures > 0;
    result.images.push_back({item.scene_id, item.im_id, failed});
    result.instances += item.instances;
    result.labelled_pixels += item.labelled;
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

VerifyResult verify_dataset(const VerifyOptions& options) {
  return DatasetVerifier(options).run();
}

// --- tables ------------------------------------------------------------------------------

namespace {

std::string worst_text(const CheckRow& row) {
  if (row.checked == 0) return "-";
  return format_value(row.worst) + (row.error_unit.empty() ? "" : " " + row.error_unit);
}

std::string summary_line(const VerifyResult& r) {
  std::ostringstream out;
  out << r.scenes << " scenes, " << r.images.size() << " images, " << r.instances << " instances, "
      << r.labelled_pixels << " labelled pixels; K = " << r.anchors_k
      << (r.anchors_from_file ? " (anchors.json)" : " (computed: no anchors.json)") << "; "
      << format_value(r.seconds) << " s. " << (r.passed() ? "PASS" : "FAIL") << ": " << r.failures()
      << " failures";
  return out.str();
}

}  // namespace

std::string format_verify_table(const VerifyResult& result) {
  size_t name_width = 5;
  for (const CheckRow& row : result.rows) name_width = std::max(name_width, row.name.size());
  std::ostringstream out;
  char line[512];
  std::snprintf(line, sizeof(line), "%-*s  %10s %-9s %8s  %-14s %s\n", int(name_width), "check",
                "checked", "", "failures", "worst", "threshold");
  out << line;
  for (const CheckRow& row : result.rows) {
    std::snprintf(line, sizeof(line), "%-*s  %10lld %-9s %8lld  %-14s %s\n", int(name_width),
                  row.name.c_str(), static_cast<long long>(row.checked), row.unit.c_str(),
                  static_cast<long long>(row.failures), worst_text(row).c_str(),
                  row.threshold.c_str());
    out << line;
  }
  for (const CheckRow& row : result.rows) {
    if (row.passed()) continue;
    out << "\nFAILED " << row.name << ": " << row.failures << " of " << row.checked << " "
        << row.unit << "\n";
    for (const std::string& example : row.examples) out << "  " << example << "\n";
    if (row.failures > static_cast<int64_t>(row.examples.size())) {
      out << "  ... and " << row.failures - static_cast<int64_t>(row.examples.size()) << " more\n";
    }
  }
  out << "\n" << summary_line(result) << "\n";
  return out.str();
}

std::string format_verify_markdown(const VerifyResult& result) {
  std::ostringstream out;
  out << "| check | checked | failures | worst | threshold |\n|---|---:|---:|---:|---|\n";
  for (const CheckRow& row : result.rows) {
    out << "| " << row.name << " | " << row.checked << " " << row.unit << " | "
        << (row.passed() ? "0" : "**" + std::to_string(row.failures) + "**") << " | "
        << worst_text(row) << " | " << row.threshold << " |\n";
  }
  for (const CheckRow& row : result.rows) {
    if (row.passed()) continue;
    out << "\n**Failed: " << row.name << "** (" << row.failures << " of " << row.checked << " "
        << row.unit << ")\n\n";
    for (const std::string& example : row.examples) out << "- " << example << "\n";
    if (row.failures > static_cast<int64_t>(row.examples.size())) {
      out << "- ... and " << row.failures - static_cast<int64_t>(row.examples.size()) << " more\n";
    }
  }
  out << "\n" << summary_line(result) << "\n";
  return out.str();
}

}  // namespace rdpn
