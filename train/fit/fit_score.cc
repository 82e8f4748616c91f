#include "train/fit/fit_score.h"

#include <algorithm>
#include <cmath>

#include "render/util/error.h"

namespace rdpn::train {

ObservedPoints ObservedPoints::every(size_t stride) const {
  RDPN_CHECK(stride >= 1) << "stride " << stride;
  ObservedPoints out;
  for (size_t i = 0; i < size(); i += stride) {
    out.cam_mm.push_back(cam_mm[i]);
    if (has_colours()) out.rgb.push_back(rgb[i]);
  }
  return out;
}

double explained_share(const ScoredModel& model, const ObservedPoints& observed,
                       const Pose& cam_from_obj, const ExplainOptions& options) {
  RDPN_CHECK(model.points != nullptr) << "no model points";
  RDPN_CHECK(!observed.has_colours() || observed.rgb.size() == observed.size())
      << observed.rgb.size() << " colours for " << observed.size() << " points";
  if (observed.size() == 0) return 0;
  const Eigen::Matrix3d r_t = cam_from_obj.R.transpose();
  const double inlier_sq = options.inlier_mm * options.inlier_mm;
  // Observed point i lies on the model; nearest[i] is its nearest model point.
  std::vector<size_t> on_model, nearest;
  for (size_t i = 0; i < observed.size(); ++i) {
    const Eigen::Vector3d obj = r_t * (observed.cam_mm[i] - cam_from_obj.t_mm);
    const size_t j = model.points->nearest(obj);
    if ((model.points->points()[j] - obj).squaredNorm() < inlier_sq) {
      on_model.push_back(i);
      nearest.push_back(j);
    }
  }
  const bool colour = options.colour_tolerance > 0 && observed.has_colours() &&
                      model.has_colours() && !on_model.empty();
  if (!colour) return static_cast<double>(on_model.size()) / observed.size();
  RDPN_CHECK(model.rgb->size() == model.points->size())
      << model.rgb->size() << " colours for " << model.points->size() << " model points";
  double cross = 0, square = 0;
  for (size_t k = 0; k < on_model.size(); ++k) {
    const Eigen::Vector3d seen = observed.rgb[on_model[k]].cast<double>();
    const Eigen::Vector3d albedo = (*model.rgb)[nearest[k]].cast<double>();
    cross += seen.dot(albedo);
    square += albedo.squaredNorm();
  }
  const double gain = square > 1e-9 ? cross / square : 1.0;
  size_t explained = 0;
  for (size_t k = 0; k < on_model.size(); ++k) {
    const Eigen::Vector3d seen = observed.rgb[on_model[k]].cast<double>();
    const Eigen::Vector3d albedo = (*model.rgb)[nearest[k]].cast<double>();
    if ((seen - gain * albedo).cwiseAbs().maxCoeff() < options.colour_tolerance) ++explained;
  }
  return static_cast<double>(explained) / observed.size();
}

}  // namespace rdpn::train
