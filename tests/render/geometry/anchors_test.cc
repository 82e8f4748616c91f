// Farthest point sampling and the nearest-anchor query.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <random>
#include <set>
#include <string>

#include "render/geometry/anchors.h"
#include "render/util/error.h"

namespace rdpn {
namespace {

float squared(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  const float dx = a.x() - b.x();
  const float dy = a.y() - b.y();
  const float dz = a.z() - b.z();
  return (dx * dx + dy * dy) + dz * dz;
}

std::vector<Eigen::Vector3f> random_cloud(size_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> uniform(-50.0f, 50.0f);
  std::vector<Eigen::Vector3f> points(n);
  for (auto& p : points)
    p = Eigen::Vector3f(uniform(rng), uniform(rng) * 0.5f, uniform(rng) * 2.0f);
  return points;
}

Eigen::Vector3f bbox_centre(const std::vector<Eigen::Vector3f>& points) {
  Eigen::Vector3f lo = points[0], hi = points[0];
  for (const auto& p : points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  return 0.5f * (lo + hi);
}

// The definition, written out naively: O(K^2 N).
std::vector<Eigen::Vector3f> reference_fps(const std::vector<Eigen::Vector3f>& points,
                                           const Eigen::Vector3f& centre, int k) {
  std::vector<size_t> chosen;
  size_t first = 0;
  for (size_t i = 0; i < points.size(); ++i) {
    if (squared(points[i], centre) > squared(points[first], centre)) first = i;
  }
  chosen.push_back(first);
  while (static_cast<int>(chosen.size()) < k) {
    size_t best = 0;
    float best_distance = -1.0f;
    for (size_t i = 0; i < points.size(); ++i) {
      float d = std::numeric_limits<float>::infinity();
      for (size_t c : chosen) d = std::min(d, squared(points[i], points[c]));
      if (d > best_distance) {
        best_distance = d;
        best = i;
      }
    }
    chosen.push_back(best);
  }
  std::vector<Eigen::Vector3f> anchors;
  for (size_t c : chosen) anchors.push_back(points[c]);
  return anchors;
}

int reference_nearest(const std::vector<Eigen::Vector3f>& anchors, const Eigen::Vector3f& p) {
  int best = 0;
  for (int i = 1; i < static_cast<int>(anchors.size()); ++i) {
    if (squared(anchors[i], p) < squared(anchors[best], p)) best = i;
  }
  return best;
}

TEST(Anchors, KDistinctVerticesFirstFarthestFromCentre) {
  const auto points = random_cloud(3000, 1);
  const Eigen::Vector3f centre = bbox_centre(points);
  const auto anchors = farthest_point_anchors(points, centre, 32);
  ASSERT_EQ(anchors.size(), 32u);
  std::set<std::tuple<float, float, float>> distinct;
  for (const auto& a : anchors) {
    distinct.insert({a.x(), a.y(), a.z()});
    EXPECT_NE(std::find(points.begin(), points.end(), a), points.end()) << "not a vertex";
  }
  EXPECT_EQ(distinct.size(), 32u);
  for (const auto& p : points) EXPECT_LE(squared(p, centre), squared(anchors[0], centre));
}

TEST(Anchors, MatchesTheDefinitionAndIsDeterministic) {
  const auto points = random_cloud(1500, 2);
  const Eigen::Vector3f centre = bbox_centre(points);
  const auto anchors = farthest_point_anchors(points, centre, 24);
  EXPECT_EQ(anchors, reference_fps(points, centre, 24));
  EXPECT_EQ(anchors, farthest_point_anchors(points, centre, 24));
}

TEST(Anchors, TiesGoToTheLowestIndex) {
  // A regular grid: many equal distances at every step.
  std::vector<Eigen::Vector3f> grid;
  for (int x = 0; x < 6; ++x)
    for (int y = 0; y < 5; ++y)
      for (int z = 0; z < 4; ++z) grid.emplace_back(x, y, z);
  const Eigen::Vector3f centre = bbox_centre(grid);
  const auto anchors = farthest_point_anchors(grid, centre, 20);
  EXPECT_EQ(anchors, reference_fps(grid, centre, 20));
  EXPECT_EQ(anchors[0], Eigen::Vector3f(0, 0, 0));  // all 8 corners tie; index 0 wins
}

TEST(Anchors, KLimits) {
  const auto points = random_cloud(1000, 3);
  const Eigen::Vector3f centre = bbox_centre(points);
  EXPECT_EQ(farthest_point_anchors(points, centre, 1).size(), 1u);
  EXPECT_EQ(farthest_point_anchors(points, centre, kMaxAnchors).size(), 256u);
  EXPECT_THROW(farthest_point_anchors(points, centre, 0), Error);
  EXPECT_THROW(farthest_point_anchors(points, centre, 257), Error);
  const std::vector<Eigen::Vector3f> few(points.begin(), points.begin() + 10);
  EXPECT_EQ(farthest_point_anchors(few, centre, 10).size(), 10u);
  try {
    farthest_point_anchors(few, centre, 11);
    ADD_FAILURE() << "K > vertex count accepted";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("at most the number of vertices (10)"),
              std::string::npos)
        << error.what();
  }
  // 12 vertices but only 4 distinct positions.
  std::vector<Eigen::Vector3f> repeated;
  for (int r = 0; r < 3; ++r)
    for (int i = 0; i < 4; ++i) repeated.push_back(points[i]);
  EXPECT_EQ(farthest_point_anchors(repeated, centre, 4).size(), 4u);
  try {
    farthest_point_anchors(repeated, centre, 5);
    ADD_FAILURE() << "K > distinct vertex count accepted";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("distinct vertices (4)"), std::string::npos)
        << error.what();
  }
}

TEST(Anchors, FpsOver20kVerticesIsFast) {
  const auto points = random_cloud(20000, 4);
  const auto start = std::chrono::steady_clock::now();
  const auto anchors = farthest_point_anchors(points, bbox_centre(points), 256);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("[ timing   ] FPS, 20000 vertices, K = 256: %.1f ms\n", seconds * 1e3);
  EXPECT_EQ(anchors.size(), 256u);
#ifdef NDEBUG
  EXPECT_LT(seconds, 0.5);
#endif
}

TEST(AnchorsNearest, EqualsBruteForceForEverySize) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> uniform(-60.0f, 60.0f);
  for (int k : {1, 2, 3, 4, 7, 8, 9, 15, 16, 17, 32, 100, 255, 256}) {
    const auto anchors = random_cloud(static_cast<size_t>(k), 100 + k);
    const AnchorSet set(anchors);
    ASSERT_EQ(set.size(), k);
    for (int q = 0; q < 2000; ++q) {
      const Eigen::Vector3f p(uniform(rng), uniform(rng), uniform(rng));
      const int found = set.nearest(p);
      ASSERT_EQ(found, reference_nearest(anchors, p)) << "K = " << k;
      // Double check in double precision: nothing is clearly nearer.
      const double d_found = (anchors[found].cast<double>() - p.cast<double>()).squaredNorm();
      for (const auto& a : anchors) {
        EXPECT_GE((a.cast<double>() - p.cast<double>()).squaredNorm(), d_found * (1 - 1e-5));
      }
    }
  }
}

TEST(AnchorsNearest, TiesGoToTheLowestIndex) {
  // Duplicates across SIMD lanes and blocks: the lowest index must win.
  std::vector<Eigen::Vector3f> anchors = random_cloud(40, 6);
  const Eigen::Vector3f target(1000, 1000, 1000);
  for (int index : {37, 13, 6, 5}) anchors[index] = target;
  AnchorSet set(anchors);
  EXPECT_EQ(set.nearest(target), 5);
  EXPECT_EQ(set.nearest(Eigen::Vector3f(999, 1001, 1000)), 5);
  // Equidistant distinct anchors.
  const AnchorSet pair({{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, 0, -1}});
  EXPECT_EQ(pair.nearest(Eigen::Vector3f(0, 0, 0)), 0);
  const AnchorSet lanes({{5, 5, 5},
                         {5, 5, 5},
                         {5, 5, 5},
                         {5, 5, 5},
                         {0, 0, 1},
                         {0, 0, -1},
                         {9, 9, 9},
                         {0, 1, 0},
                         {0, 0, 1}});
  EXPECT_EQ(lanes.nearest(Eigen::Vector3f(0, 0, 0)), 4);
  EXPECT_EQ(lanes.nearest(Eigen::Vector3f(5, 5, 5)), 0);
}

TEST(AnchorsNearest, FastEnoughForAFrame) {
  const auto anchors = random_cloud(256, 7);
  const AnchorSet set(anchors);
  const auto queries = random_cloud(300000, 8);
  const auto start = std::chrono::steady_clock::now();
  long long checksum = 0;
  for (const auto& q : queries) checksum += set.nearest(q);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("[ timing   ] nearest(), 300000 queries, K = 256: %.1f ms (checksum %lld)\n",
              seconds * 1e3, checksum);
#ifdef NDEBUG
  EXPECT_LT(seconds, 1.0);
#endif
}

}  // namespace
}  // namespace rdpn
