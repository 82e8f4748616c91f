#pragma once
// What `rdpn-train eval` writes into its output folder, from an EvalResult (evaluation.h):
//   {method}_{dataset}-{split}.csv  BOP results (bop_toolkit's format, every estimate)
//   targets.csv                     one row per target: its errors (inf = no estimate)
//   metrics.md, metrics.json        the per-object table (below), the mean over objects and
//                                   the pooled targets; then why targets miss 0.1 d
//   add_curve.png                   ADD(-S) accuracy against the threshold (0..0.2 diameter)
//   adds_auc_curve.png              ADD-S accuracy against the threshold (0..100 mm): its area
//                                   is the AUC of YCB-Video
//   overlays.jpg                    predicted (green) and true (blue) outlines on sample images
//   index.md                        all of it on one page
#include <filesystem>
#include <string>
#include <vector>

#include "train/eval/evaluation.h"

namespace rdpn::train {

/// One row of the metrics table. Recalls and ARs in [0, 1]; NaN where not measured (VSD off).
struct MetricsRow {
  std::string name;  // "8" (obj_id), "mean" (over objects), "all" (pooled targets)
  int obj_id = 0;    // 0 for mean / all
  int targets = 0, estimated = 0;
  double add_002 = 0, add_005 = 0, add_010 = 0;  // ADD(-S) < 0.02 d, 0.05 d, 0.1 d
  double auc_adds = 0, auc_add_or_adds = 0;      // thresholds up to 100 mm
  double deg2cm2 = 0, deg5cm5 = 0, deg10cm10 = 0;
  double ar_vsd = 0, ar_mssd = 0, ar_mspd = 0, ar = 0;  // BOP 2019
  double median_re_deg = 0, median_te_mm = 0;           // of the estimated targets
  // Of the targets that miss ADD(-S) 0.1 d (misses_010 of them): the shares that still miss
  // with the true translation put in (rotation at fault), with the true rotation put in
  // (translation at fault), and either way (both at fault). NaN when none misses.
  int misses_010 = 0;
  double miss_rotation = 0, miss_translation = 0, miss_both = 0;
};

/// Per object (sorted by obj_id), then "mean" (mean of the object rows) and "all" (every target
/// pooled, thresholds relative to each target's own diameter).
std::vector<MetricsRow> summarise(const EvalResult& result);

/// The table as Markdown (percentages with one decimal).
std::string metrics_markdown(const std::vector<MetricsRow>& rows);
/// Why targets miss ADD(-S) 0.1 d, per row, as Markdown (percentages of the misses).
std::string misses_markdown(const std::vector<MetricsRow>& rows);

/// Writes every file listed above into `out` (created), each atomically.
void write_eval_report(const std::filesystem::path& out, const EvalResult& result);

}  // namespace rdpn::train
