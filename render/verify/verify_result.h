#pragma once
// The result of a label verification run (verify.h): one table row per check, the checked
// images and the totals. The rows are in the fixed order of label_checks.h (VerifyRow).
#include <cstdint>
#include <string>
#include <vector>

namespace rdpn {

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
  std::vector<CheckRow> rows;         // fixed order (VerifyRow, label_checks.h)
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

}  // namespace rdpn
