#include "train/eval/eval_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "render/util/atomic_file.h"
#include "train/metrics/accuracy.h"
#include "train/report/bop_results.h"
#include "train/report/curve_plot.h"
#include "train/report/pose_overlay.h"

namespace rdpn::train {
namespace fs = std::filesystem;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double median(std::vector<double> values) {
  if (values.empty()) return kNaN;
  auto mid = values.begin() + values.size() / 2;
  std::nth_element(values.begin(), mid, values.end());
  return *mid;
}

double share(const std::vector<const TargetEval*>& targets,
             const std::function<bool(const TargetEval&)>& pass) {
  if (targets.empty()) return kNaN;
  size_t n = 0;
  for (const TargetEval* t : targets) n += pass(*t) ? 1 : 0;
  return static_cast<double>(n) / targets.size();
}

MetricsRow row_of(const std::string& name, int obj_id, const std::vector<const TargetEval*>& ts,
                  const EvalResult& result) {
  MetricsRow r;
  r.name = name;
  r.obj_id = obj_id;
  r.targets = static_cast<int>(ts.size());
  std::vector<double> add_norm, adds_mm, add_or_adds_mm, mssd_norm, mspd_px, re, te;
  std::vector<std::vector<double>> vsd;
  bool have_vsd = true;
  for (const TargetEval* t : ts) {
    const double d = result.objects.at(t->obj_id).diameter_mm;
    r.estimated += t->found ? 1 : 0;
    add_norm.push_back(t->add_or_adds / d);
    adds_mm.push_back(t->adds);
    add_or_adds_mm.push_back(t->add_or_adds);
    mssd_norm.push_back(t->mssd / d);
    mspd_px.push_back(t->mspd);
    if (t->found) {
      re.push_back(t->re_deg);
      te.push_back(t->te_mm);
    }
    if (t->vsd.empty()) have_vsd = false;
    vsd.push_back(t->vsd);
  }
  r.add_002 = metrics::recall(add_norm, 0.02);
  r.add_005 = metrics::recall(add_norm, 0.05);
  r.add_010 = metrics::recall(add_norm, 0.10);
  r.auc_adds = metrics::auc(adds_mm, 100.0);
  r.auc_add_or_adds = metrics::auc(add_or_adds_mm, 100.0);
  const auto within = [&](double deg, double mm) {
    return share(ts, [=](const TargetEval& t) { return t.re_deg < deg && t.te_mm < mm; });
  };
  r.deg2cm2 = within(2, 20);
  r.deg5cm5 = within(5, 50);
  r.deg10cm10 = within(10, 100);
  // MSSD thresholds are fractions of each target's diameter: the normalised errors against
  // BOP's fractions 0.05..0.5.
  r.ar_mssd = metrics::average_recall(mssd_norm, metrics::bop19_mssd_thresholds(1.0));
  r.ar_mspd = metrics::average_recall(mspd_px, metrics::bop19_mspd_thresholds(result.image_width));
  r.ar_vsd = have_vsd && !ts.empty()
                 ? metrics::average_recall_vsd(vsd, metrics::bop19_vsd_correct_thresholds())
                 : kNaN;
  r.ar =
      std::isnan(r.ar_vsd) ? (r.ar_mssd + r.ar_mspd) / 2 : (r.ar_vsd + r.ar_mssd + r.ar_mspd) / 3;
  r.median_re_deg = median(re);
  r.median_te_mm = median(te);
  const auto misses_with = [&](const TargetEval& t, double error) {
    return error >= 0.1 * result.objects.at(t.obj_id).diameter_mm;
  };
  std::vector<const TargetEval*> misses;
  for (const TargetEval* t : ts)
    if (misses_with(*t, t->add_or_adds)) misses.push_back(t);
  r.misses_010 = static_cast<int>(misses.size());
  r.miss_rotation =
      share(misses, [&](const TargetEval& t) { return misses_with(t, t.add_or_adds_true_t); });
  r.miss_translation =
      share(misses, [&](const TargetEval& t) { return misses_with(t, t.add_or_adds_true_r); });
  r.miss_both = share(misses, [&](const TargetEval& t) {
    return misses_with(t, t.add_or_adds_true_t) && misses_with(t, t.add_or_adds_true_r);
  });
  return r;
}

std::string percent(double v) {
  if (std::isnan(v)) return "-";
  char text[16];
  std::snprintf(text, sizeof(text), "%.1f", 100 * v);
  return text;
}

std::string number(double v, const char* format = "%.2f") {
  if (std::isnan(v)) return "-";
  if (std::isinf(v)) return "inf";
  char text[32];
  std::snprintf(text, sizeof(text), format, v);
  return text;
}

nlohmann::json json_number(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
}

nlohmann::json row_json(const MetricsRow& r) {
  return {{"name", r.name},
          {"obj_id", r.obj_id},
          {"targets", r.targets},
          {"estimated", r.estimated},
          {"add_s_0.02d", json_number(r.add_002)},
          {"add_s_0.05d", json_number(r.add_005)},
          {"add_s_0.1d", json_number(r.add_010)},
          {"auc_adds", json_number(r.auc_adds)},
          {"auc_add_s", json_number(r.auc_add_or_adds)},
          {"2deg_2cm", json_number(r.deg2cm2)},
          {"5deg_5cm", json_number(r.deg5cm5)},
          {"10deg_10cm", json_number(r.deg10cm10)},
          {"ar_vsd", json_number(r.ar_vsd)},
          {"ar_mssd", json_number(r.ar_mssd)},
          {"ar_mspd", json_number(r.ar_mspd)},
          {"ar", json_number(r.ar)},
          {"median_re_deg", json_number(r.median_re_deg)},
          {"median_te_mm", json_number(r.median_te_mm)},
          {"misses_0.1d", r.misses_010},
          {"miss_rotation_at_fault", json_number(r.miss_rotation)},
          {"miss_translation_at_fault", json_number(r.miss_translation)},
          {"miss_both_at_fault", json_number(r.miss_both)}};
}

// bop_toolkit parses METHOD_DATASET-SPLIT[-SPLITTYPE].csv: the method and the dataset lose '_'
// and '-'; a split "test_pbr" becomes "test-pbr" (split "test", type "pbr").
std::string bop_name_part(std::string text) {
  text.erase(std::remove_if(text.begin(), text.end(), [](char c) { return c == '_' || c == '-'; }),
             text.end());
  return text;
}

std::string bop_split_part(std::string text) {
  std::replace(text.begin(), text.end(), '_', '-');
  return text;
}

std::string targets_csv(const EvalResult& result) {
  std::ostringstream s;
  s.precision(9);
  s << "scene_id,im_id,gt_index,obj_id,visib_fract,found,score,add_mm,adds_mm,add_s_mm,re_deg,"
       "te_mm,mssd_mm,mspd_px,vsd_mean\n";
  for (const TargetEval& t : result.targets) {
    double vsd_mean = kNaN;
    if (!t.vsd.empty()) {
      vsd_mean = 0;
      for (const double e : t.vsd) vsd_mean += e / t.vsd.size();
    }
    s << t.scene_id << "," << t.im_id << "," << t.gt_index << "," << t.obj_id << ","
      << t.visib_fract << "," << (t.found ? 1 : 0) << "," << t.score << "," << t.add << ","
      << t.adds << "," << t.add_or_adds << "," << t.re_deg << "," << t.te_mm << "," << t.mssd << ","
      << t.mspd << "," << vsd_mean << "\n";
  }
  return s.str();
}

std::vector<report::Curve> add_curves(const EvalResult& result, bool normalised, double max,
                                      bool adds_only) {
  std::map<int, std::vector<double>> per_object;
  std::vector<double> all;
  for (const TargetEval& t : result.targets) {
    const double e = adds_only ? t.adds : t.add_or_adds;
    const double v = normalised ? e / result.objects.at(t.obj_id).diameter_mm : e;
    per_object[t.obj_id].push_back(v);
    all.push_back(v);
  }
  std::vector<report::Curve> curves;
  for (const auto& [obj_id, errors] : per_object)
    curves.push_back({"obj " + std::to_string(obj_id), metrics::accuracy_curve(errors, max, 100)});
  if (per_object.size() > 1) curves.push_back({"all", metrics::accuracy_curve(all, max, 100)});
  return curves;
}

}  // namespace

std::vector<MetricsRow> summarise(const EvalResult& result) {
  std::map<int, std::vector<const TargetEval*>> per_object;
  std::vector<const TargetEval*> all;
  for (const TargetEval& t : result.targets) {
    per_object[t.obj_id].push_back(&t);
    all.push_back(&t);
  }
  std::vector<MetricsRow> rows;
  for (const auto& [obj_id, ts] : per_object)
    rows.push_back(row_of(std::to_string(obj_id), obj_id, ts, result));
  if (rows.empty()) return rows;
  MetricsRow mean;
  mean.name = "mean";
  double* const fields[] = {
      &mean.add_002, &mean.add_005, &mean.add_010,       &mean.auc_adds,    &mean.auc_add_or_adds,
      &mean.deg2cm2, &mean.deg5cm5, &mean.deg10cm10,     &mean.ar_vsd,      &mean.ar_mssd,
      &mean.ar_mspd, &mean.ar,      &mean.median_re_deg, &mean.median_te_mm};
  const size_t objects = rows.size();
  for (size_t r = 0; r < objects; ++r) {
    const MetricsRow& o = rows[r];
    mean.targets += o.targets;
    mean.estimated += o.estimated;
    mean.misses_010 += o.misses_010;
    const double values[] = {o.add_002,         o.add_005,     o.add_010, o.auc_adds,
                             o.auc_add_or_adds, o.deg2cm2,     o.deg5cm5, o.deg10cm10,
                             o.ar_vsd,          o.ar_mssd,     o.ar_mspd, o.ar,
                             o.median_re_deg,   o.median_te_mm};
    for (size_t f = 0; f < std::size(values); ++f) *fields[f] += values[f] / objects;
  }
  // Shares of the misses are not averaged over objects (an object without misses has none):
  // the pooled "all" row has them.
  mean.miss_rotation = mean.miss_translation = mean.miss_both = kNaN;
  rows.push_back(mean);
  rows.push_back(row_of("all", 0, all, result));
  return rows;
}

std::string metrics_markdown(const std::vector<MetricsRow>& rows) {
  std::ostringstream s;
  s << "| obj | targets | estimated | ADD(-S) 0.02d | 0.05d | 0.1d | AUC ADD-S | AUC ADD(-S) | "
       "2deg 2cm | 5deg 5cm | 10deg 10cm | AR_VSD | AR_MSSD | AR_MSPD | AR | median re (deg) | "
       "median te (mm) |\n";
  s << "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const MetricsRow& r : rows)
    s << "| " << r.name << " | " << r.targets << " | " << r.estimated << " | " << percent(r.add_002)
      << " | " << percent(r.add_005) << " | " << percent(r.add_010) << " | " << percent(r.auc_adds)
      << " | " << percent(r.auc_add_or_adds) << " | " << percent(r.deg2cm2) << " | "
      << percent(r.deg5cm5) << " | " << percent(r.deg10cm10) << " | " << percent(r.ar_vsd) << " | "
      << percent(r.ar_mssd) << " | " << percent(r.ar_mspd) << " | " << percent(r.ar) << " | "
      << number(r.median_re_deg) << " | " << number(r.median_te_mm, "%.1f") << " |\n";
  return s.str();
}

std::string misses_markdown(const std::vector<MetricsRow>& rows) {
  std::ostringstream s;
  s << "Targets that miss ADD(-S) 0.1d: still missing with the true translation (rotation at "
       "fault), with the true rotation (translation at fault), either way (both), % of the "
       "misses.\n\n";
  s << "| obj | misses 0.1d | rotation at fault | translation at fault | both |\n";
  s << "|---|---|---|---|---|\n";
  for (const MetricsRow& r : rows)
    s << "| " << r.name << " | " << r.misses_010 << " | " << percent(r.miss_rotation) << " | "
      << percent(r.miss_translation) << " | " << percent(r.miss_both) << " |\n";
  return s.str();
}

void write_eval_report(const fs::path& out, const EvalResult& result) {
  ensure_writable_directory(out);
  const std::vector<MetricsRow> rows = summarise(result);
  const std::string results_csv = bop_name_part(result.method) + "_" +
                                  bop_name_part(result.dataset) + "-" +
                                  bop_split_part(result.split) + ".csv";
  report::write_bop_results(out / results_csv, result.estimates);
  write_file_atomic(out / "targets.csv", targets_csv(result));

  const double per_object_ms =
      result.estimated_objects > 0 ? 1000 * result.estimator_seconds / result.estimated_objects : 0;
  const double per_image_ms =
      result.images > 0 ? 1000 * result.estimator_seconds / result.images : 0;
  std::ostringstream head;
  head << "method " << result.method << ", " << result.dataset << "/" << result.split << ": "
       << result.images << " images, " << result.targets.size() << " targets, "
       << result.estimated_objects << " estimates; " << number(per_object_ms, "%.1f")
       << " ms per object, " << number(per_image_ms, "%.1f") << " ms per image (estimator only)\n";
  const std::string table = metrics_markdown(rows) + "\n" + misses_markdown(rows);
  write_file_atomic(out / "metrics.md", head.str() + "\n" + table);

  nlohmann::json json;
  json["method"] = result.method;
  json["dataset"] = result.dataset;
  json["split"] = result.split;
  json["images"] = result.images;
  json["targets"] = result.targets.size();
  json["ms_per_object"] = per_object_ms;
  json["ms_per_image"] = per_image_ms;
  json["rows"] = nlohmann::json::array();
  for (const MetricsRow& r : rows) json["rows"].push_back(row_json(r));
  write_file_atomic(out / "metrics.json", json.dump(2) + "\n");

  report::write_curve_plot(out / "add_curve.png", "ADD(-S) accuracy", "threshold (x diameter)",
                           add_curves(result, true, 0.2, false));
  report::write_curve_plot(out / "adds_auc_curve.png", "ADD-S accuracy (area = AUC)",
                           "threshold (mm)", add_curves(result, false, 100, true));
  std::string page = "# Evaluation: " + result.method + " on " + result.dataset + "/" +
                     result.split + "\n\n" + head.str() + "\n" + table +
                     "\nADD(-S) uses ADD-S for the symmetric objects of models_info.json. AUCs "
                     "up to 100 mm. AR as BOP 2019 (VSD, MSSD, MSPD).\n\n"
                     "![ADD(-S) curves](add_curve.png)\n\n![ADD-S curves](adds_auc_curve.png)\n";
  if (!result.overlays.empty()) {
    report::write_overlay_sheet(out / "overlays.jpg", result.overlays, result.overlay_captions);
    page += "\nPredicted (green) and true (blue) outlines:\n\n![overlays](overlays.jpg)\n";
  }
  page += "\nFiles: `" + results_csv +
          "` (BOP results), `targets.csv` (per-target errors), "
          "`metrics.json`.\n";
  write_file_atomic(out / "index.md", page);
}

}  // namespace rdpn::train
