#pragma once
// Anchors: K points of a model chosen by farthest point sampling over its vertices, and the
// nearest-anchor query that defines region labels (DESIGN.md section 3).
#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace rdpn {

inline constexpr int kMaxAnchors = 256;
/// K where nothing says otherwise (no anchors.json, no setting): the paper's 32.
inline constexpr int kDefaultAnchors = 32;

/// Farthest point sampling over `vertices_mm`, started from the vertex farthest from
/// `bbox_centre_mm` (ties: lowest index), each next anchor the vertex whose distance to the
/// chosen set is largest (ties: lowest index). Deterministic. Requires 1 <= k <= kMaxAnchors and
/// k <= number of distinct vertices; throws rdpn::Error otherwise.
std::vector<Eigen::Vector3f> farthest_point_anchors(const std::vector<Eigen::Vector3f>& vertices_mm,
                                                    const Eigen::Vector3f& bbox_centre_mm, int k);

/// Nearest-anchor lookup with the exact tie rule the label files use: squared Euclidean distance
/// computed in float as (dx*dx + dy*dy) + dz*dz, smallest wins, ties to the lowest index.
/// Region label = 1 + returned index (0 is background).
class AnchorSet {
 public:
  AnchorSet() = default;
  explicit AnchorSet(std::vector<Eigen::Vector3f> anchors_mm);

  int size() const { return static_cast<int>(anchors_.size()); }
  const std::vector<Eigen::Vector3f>& anchors_mm() const { return anchors_; }
  const Eigen::Vector3f& operator[](int index) const { return anchors_[index]; }

  /// Index (0-based) of the anchor nearest to `xyz_obj_mm`.
  int nearest(const Eigen::Vector3f& xyz_obj_mm) const;

 private:
  std::vector<Eigen::Vector3f> anchors_;
  // Structure-of-arrays copy for the vectorised scan.
  std::vector<float> x_, y_, z_;
};

}  // namespace rdpn
