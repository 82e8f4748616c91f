#pragma once
// Label verification: checks that the labels of a BOP split (label files, depth, masks,
// scene_gt_info) agree with its poses, cameras and models, and writes a report of them.
//
// The reference is the split's own ground truth: the GT poses are rendered again with
// LabelRenderer (one ray per pixel centre, the same label pass that wrote the files) and every
// stored file is compared with what the poses, the camera and the models imply. Each check
// counts its items (instances, images or anchors), the items that fail, and the worst error
// found. Geometry outside the ground truth (floors, distractors) is allowed to hide objects:
// where the stored label file says "no instance" at a depth nearer than the rendered object,
// the rendered pixel is taken as hidden.
#include <cstdint>
#include <filesystem>
#include <limits>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "render/io/bop_io.h"
#include "render/io/label_file.h"
#include "render/models/object_db.h"
#include "render/raycast/label_renderer.h"

namespace rdpn {

/// Options of a verification run; tolerances in millimetres unless named otherwise.
struct VerifyOptions {
  std::filesystem::path dataset_dir;  // DATASET (holds camera.json, models/, SPLIT/)
  std::string split;                  // e.g. "train_pbr", "test"
  std::filesystem::path models_dir;   // empty: DATASET/models
  int default_anchors = 32;           // K, used only when models has no anchors.json
  // Scene ids to check: [scene_first, scene_last], inclusive (defaults: all).
  int scene_first = 0;
  int scene_last = std::numeric_limits<int>::max();

  double decode_tol_mm = 1e-3;       // |anchor[region-1] + residual - obj|
  double geometry_tol_mm = 0.01;     // |R obj + t - backproject(label depth)|
  double depth_png_extra_mm = 1e-3;  // PNG depth: |z - value*scale| <= scale/2 + this + rel*z
  double depth_png_rel = 1e-6;
  double labels_tol_mm = 1e-3;         // stored vs rendered object coordinates and depth
  double visib_fract_tol = 1e-6;       // stored vs recomputed visib_fract
  double anchor_vertex_tol_mm = 1e-3;  // an anchor's distance to the nearest model vertex
  double focal_min_px = 50, focal_max_px = 20000;
  double median_depth_rel_tol = 0.05;  // |median PNG depth / median rendered depth - 1|
  // Stored "no instance" pixels nearer than the rendered object by more than this are taken as
  // hidden by geometry outside the ground truth.
  double occluder_margin_mm = 0.01;
  int max_examples = 10;  // failure descriptions kept per check
};

/// One line of the verification table.
struct CheckRow {
  std::string name;                   // e.g. "decoding: anchor + residual = obj"
  std::string unit;                   // what `checked` counts: "instances", "images", "objects"
  int64_t checked = 0;                // items checked
  int64_t failures = 0;               // items that failed
  double worst = 0;                   // largest error seen over all items (failed or not)
  std::string error_unit;             // unit of `worst` ("mm", "px", "ratio")
  std::string threshold;              // the tolerance, as text (it may depend on the image)
  std::vector<std::string> examples;  // the first failures, "scene 0 im 3 gt 1: ..."

  bool passed() const { return failures == 0; }
};

/// One checked image and how many checks failed on it.
struct VerifiedImage {
  int scene_id = 0;
  int im_id = 0;
  int failed_checks = 0;
};

struct VerifyResult {
  std::vector<CheckRow> rows;         // fixed order (see verify.cc)
  std::vector<VerifiedImage> images;  // in (scene_id, im_id) order
  int scenes = 0;
  int64_t instances = 0;
  int64_t labelled_pixels = 0;
  int anchors_k = 0;               // anchors per object (the first object's count when they differ)
  bool anchors_from_file = false;  // models/anchors.json was present
  double seconds = 0;              // wall time of verify()

  bool passed() const;
  int64_t failures() const;
};

/// Everything verification reads and renders for one image.
struct VerifyFrame {
  int scene_id = 0;
  int im_id = 0;
  ImageCamera camera;
  std::vector<GtInstance> gt;
  std::vector<GtInfo> gt_info;  // stored scene_gt_info.json entries (may be missing: empty)
  bool has_gt_info = false;
  LabelImage stored;                // labels/{im_id:06d}.exr
  std::vector<float> depth_png_mm;  // depth/{im_id:06d}.png * depth_scale
  std::vector<cv::Mat> mask;        // mask/, CV_8U, one per instance
  std::vector<cv::Mat> mask_visib;  // mask_visib/, CV_8U, one per instance
  cv::Mat rgb;                      // rgb/ (BGR) when present, else empty
  RenderedFrame rendered;           // the GT poses rendered again (hits left empty)
  // rendered.labels.instance with pixels hidden by geometry outside the ground truth set to 0.
  std::vector<uint32_t> reference_instance;
};

/// A loaded split: models, renderer and the list of images. Throws rdpn::Error (naming the file)
/// for a missing or unreadable dataset, split, models folder or scene file.
class DatasetVerifier {
 public:
  explicit DatasetVerifier(VerifyOptions options);
  ~DatasetVerifier();
  DatasetVerifier(const DatasetVerifier&) = delete;
  DatasetVerifier& operator=(const DatasetVerifier&) = delete;

  /// Runs every check, parallel over images; the result does not depend on the thread count.
  /// Throws rdpn::Error for unusable input (missing label, depth or mask files, unknown obj_id).
  VerifyResult run() const;

  /// Reads and renders one image (what run() checks, and what the report draws).
  VerifyFrame load_frame(int scene_id, int im_id) const;

  const VerifyOptions& options() const { return options_; }
  const ObjectDb& db() const { return *db_; }

 private:
  struct Scene;
  VerifyOptions options_;
  std::unique_ptr<ObjectDb> db_;
  std::unique_ptr<LabelRenderer> renderer_;
  std::vector<Scene> scenes_;
  bool anchors_from_file_ = false;
  const Scene& scene(int scene_id) const;
};

/// verify in one call: DatasetVerifier(options).run().
VerifyResult verify_dataset(const VerifyOptions& options);

/// The table as plain text (one line per check, then the failure examples).
std::string format_verify_table(const VerifyResult& result);
/// The table as Markdown.
std::string format_verify_markdown(const VerifyResult& result);

struct ReportOptions {
  std::filesystem::path dir;  // created; files inside are replaced atomically
  int max_images = 8;         // images drawn: those with failures first, then spread over the rest
};

/// Writes the report: for each sampled image PNGs of the region map (a fixed palette per
/// anchor), residual magnitude, object coordinates as colour (normalised by the model bbox),
/// geometry error heat maps (label depth and PNG depth) and mask overlays on the RGB image;
/// and index.md with the table and the pictures. Returns the path of index.md.
std::filesystem::path write_verify_report(const DatasetVerifier& verifier,
                                          const VerifyResult& result, const ReportOptions& options);

}  // namespace rdpn
