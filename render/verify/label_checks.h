#pragma once
// Internal to render/verify: the label checks of verify.h, one table row each. The checks of
// one image (1-6, 8) add to CheckTallies; the anchor checks (7) run once per models folder.
// Tallies are merged in image order, so the table does not depend on the thread count. Errors
// are in millimetres unless the row's error_unit says otherwise; tolerances are VerifyOptions'.
#include <algorithm>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "render/models/object_db.h"
#include "render/verify/verify_frame.h"
#include "render/verify/verify_options.h"
#include "render/verify/verify_result.h"

namespace rdpn {

/// The rows of the table (VerifyResult::rows), in this order.
enum VerifyRow {
  kDecoding,
  kRegion,
  kGeometryLabelDepth,
  kGeometryPngDepth,
  kMaskVisibRule,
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

/// The rows with their names, units and thresholds (from `o`), nothing counted yet.
std::vector<CheckRow> empty_check_rows(const VerifyOptions& o);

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

/// Adds `from` to `rows` (indexed by VerifyRow), keeping at most `max_examples` examples a row.
void merge_tallies(const Tallies& from, std::vector<CheckRow>& rows, int max_examples);

/// Checks 1-6 and 8 on one loaded image (the models of its instances from `db`).
Tallies check_frame(const VerifyFrame& f, const ObjectDb& db, const VerifyOptions& o);

/// Check 7: the anchors of every object of `db` against its model; merged into `rows`.
void check_anchors(const ObjectDb& db, const VerifyOptions& o, std::vector<CheckRow>& rows);

}  // namespace rdpn
