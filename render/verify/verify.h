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
//
// This header is the verifier's public API: the options (verify_options.h), the result
// (verify_result.h), one loaded image (verify_frame.h), the driver below, the tables
// (verify_table.h) and the report. The checks themselves are in label_checks.h.
#include <filesystem>
#include <memory>
#include <vector>

#include "render/models/object_db.h"
#include "render/raycast/label_renderer.h"
#include "render/verify/verify_frame.h"
#include "render/verify/verify_options.h"
#include "render/verify/verify_result.h"
#include "render/verify/verify_table.h"

namespace rdpn {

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
