// Pose-error metrics on real-size models: ADD-S by the k-d tree against brute force, and MSSD /
// MSPD over a continuous-symmetry set (pruned search against the plain double loop), with the
// ratios measured in this run. Single-threaded; poses are realistic estimates (the ground truth
// perturbed by up to ~0.2 rad and ~10 mm).
//   rdpn_bench_metrics [--poses 4] [--sphere-vertices 50000] [MODEL.ply ...]
// Without models a UV sphere of about --sphere-vertices points stands in (it is always added
// when --sphere-vertices > 0).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "render/models/mesh_files.h"
#include "train/metrics/pose_error.h"
#include "train/metrics/symmetry.h"

namespace {
using namespace rdpn;
using namespace rdpn::metrics;
using Clock = std::chrono::steady_clock;

struct Model {
  std::string name;
  std::vector<Eigen::Vector3d> points;
};

Model sphere_model(int vertices) {
  const int stacks = std::max(4, static_cast<int>(std::sqrt(vertices / 2.0)));
  const int slices = 2 * stacks;
  Model model{"UV sphere r = 50 mm", {{0, 0, 50}, {0, 0, -50}}};
  for (int stack = 1; stack < stacks; ++stack) {
    const double theta = M_PI * stack / stacks;
    for (int slice = 0; slice < slices; ++slice) {
      const double phi = 2 * M_PI * slice / slices;
      model.points.emplace_back(50 * std::sin(theta) * std::cos(phi),
                                50 * std::sin(theta) * std::sin(phi), 50 * std::cos(theta));
    }
  }
  return model;
}

Model ply_model(const std::filesystem::path& file) {
  const TriangleMesh mesh = import_mesh(file);
  Model model{file.filename().string(), {}};
  for (const auto& v : mesh.vertices_mm) model.points.push_back(v.cast<double>());
  return model;
}

std::vector<std::pair<Pose, Pose>> pose_pairs(int count) {  // (est, gt)
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(-1, 1);
  std::vector<std::pair<Pose, Pose>> pairs;
  for (int i = 0; i < count; ++i) {
    const Eigen::Quaterniond q(unit(rng), unit(rng), unit(rng), unit(rng));
    const Pose gt{q.normalized().toRotationMatrix(),
                  {100 * unit(rng), 100 * unit(rng), 700 + 200 * unit(rng)}};
    const Eigen::Vector3d axis(unit(rng), unit(rng), unit(rng));
    const Pose est{Eigen::AngleAxisd(0.2 * unit(rng), axis.normalized()).toRotationMatrix() * gt.R,
                   gt.t_mm + 10 * Eigen::Vector3d(unit(rng), unit(rng), unit(rng))};
    pairs.push_back({est, gt});
  }
  return pairs;
}

/// bop_toolkit's mssd / mspd as written: every symmetry, every point.
double mssd_plain(const ModelPoints& model, const Pose& est, const Pose& gt,
                  const std::vector<Pose>& symmetries) {
  double best = INFINITY;
  for (const Pose& s : symmetries) {
    const Pose gt_s = gt * s;
    double worst = 0;
    for (const auto& x : model.points()) {
      worst = std::max(worst, (est.apply(x) - gt_s.apply(x)).norm());
    }
    best = std::min(best, worst);
  }
  return best;
}

double mspd_plain(const ModelPoints& model, const Pose& est, const Pose& gt,
                  const std::vector<Pose>& symmetries, const Intrinsics& k) {
  double best = INFINITY;
  for (const Pose& s : symmetries) {
    const Pose gt_s = gt * s;
    double worst = 0;
    for (const auto& x : model.points()) {
      worst = std::max(worst, (k.project(est.apply(x)) - k.project(gt_s.apply(x))).norm());
    }
    best = std::min(best, worst);
  }
  return best;
}

/// A continuous symmetry about z through the points' centroid, and a 180-degree turn about x:
/// (1 + 1) x 315 transforms (bop's default discretisation).
std::vector<Pose> symmetry_set(const std::vector<Eigen::Vector3d>& points) {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const auto& p : points) centre += p;
  centre /= static_cast<double>(points.size());
  ModelInfo info;
  const double cy = 2 * centre.y(), cz = 2 * centre.z();  // Rx(180) about the centroid
  read_symmetries_json(
      {{"symmetries_continuous",
        nlohmann::json::array(
            {{{"axis", {0, 0, 1}}, {"offset", {centre.x(), centre.y(), centre.z()}}}})},
       {"symmetries_discrete",
        nlohmann::json::array({{1, 0, 0, 0, 0, -1, 0, cy, 0, 0, -1, cz, 0, 0, 0, 1}})}},
      "bench", info.symmetries);
  return symmetry_transforms(info);
}

using PosePairs = std::vector<std::pair<Pose, Pose>>;  // (est, gt)
using Metric = std::function<double(const Pose&, const Pose&)>;

/// Milliseconds per evaluation of `metric`, over all `pairs`, `rounds` times; the values of the
/// last round in `values` when given.
double ms_per_eval(const Metric& metric, const PosePairs& pairs, int rounds,
                   std::vector<double>* values = nullptr) {
  std::vector<double> results(pairs.size());
  const auto start = Clock::now();
  for (int round = 0; round < rounds; ++round) {
    for (size_t i = 0; i < pairs.size(); ++i) results[i] = metric(pairs[i].first, pairs[i].second);
  }
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  if (values) *values = std::move(results);
  return 1e3 * seconds / (rounds * static_cast<double>(pairs.size()));
}

/// Times `fast` (3 rounds) against `reference` (1 round: the slow one) and prints both, their
/// ratio and the largest relative difference of their values.
void compare(const char* fast_label, const Metric& fast, const char* reference_label,
             const Metric& reference, const PosePairs& pairs) {
  std::vector<double> fast_values, reference_values;
  const double fast_ms = ms_per_eval(fast, pairs, 3, &fast_values);
  const double reference_ms = ms_per_eval(reference, pairs, 1, &reference_values);
  double max_rel = 0;
  for (size_t i = 0; i < pairs.size(); ++i) {
    max_rel =
        std::max(max_rel, std::abs(fast_values[i] - reference_values[i]) / reference_values[i]);
  }
  std::printf("  %-24s %10.3f ms/eval\n", fast_label, fast_ms);
  std::printf("  %-24s %10.3f ms/eval   ratio %.1fx, max rel diff %.1e\n", reference_label,
              reference_ms, reference_ms / fast_ms, max_rel);
}

Intrinsics lmo_like_camera() {
  Intrinsics k;
  k.fx = 572.4;
  k.fy = 573.6;
  k.cx = 325.3;
  k.cy = 242.0;
  k.width = 640;
  k.height = 480;
  return k;
}

void bench_model(const Model& model, int poses) {
  const auto build_start = Clock::now();
  const ModelPoints points(model.points);
  const double build_ms = 1e3 * std::chrono::duration<double>(Clock::now() - build_start).count();
  const PosePairs pairs = pose_pairs(poses);
  const std::vector<Pose> symmetries = symmetry_set(model.points);
  const Intrinsics k = lmo_like_camera();
  std::printf("%s: %zu points, k-d tree built in %.2f ms, %d poses, %zu symmetries\n",
              model.name.c_str(), points.size(), build_ms, poses, symmetries.size());

  const Metric add = [&](const Pose& e, const Pose& g) { return points.add(e, g); };
  std::printf("  %-24s %10.3f ms/eval\n", "ADD", ms_per_eval(add, pairs, 3));
  compare(
      "ADD-S k-d tree", [&](const Pose& e, const Pose& g) { return points.adds(e, g); },
      "ADD-S brute force",
      [&](const Pose& e, const Pose& g) { return points.adds_brute_force(e, g); }, pairs);
  compare(
      "MSSD pruned", [&](const Pose& e, const Pose& g) { return points.mssd(e, g, symmetries); },
      "MSSD plain loop",
      [&](const Pose& e, const Pose& g) { return mssd_plain(points, e, g, symmetries); }, pairs);
  compare(
      "MSPD pruned", [&](const Pose& e, const Pose& g) { return points.mspd(e, g, symmetries, k); },
      "MSPD plain loop",
      [&](const Pose& e, const Pose& g) { return mspd_plain(points, e, g, symmetries, k); }, pairs);
}

}  // namespace

int main(int argc, char** argv) {
  int poses = 4, sphere_vertices = 50000;
  std::vector<std::filesystem::path> files;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if ((arg == "--poses" || arg == "--sphere-vertices") && i + 1 < argc) {
      (arg == "--poses" ? poses : sphere_vertices) = std::atoi(argv[++i]);
    } else if (arg.rfind("--", 0) == 0) {
      std::fprintf(stderr,
                   "usage: rdpn_bench_metrics [--poses N] [--sphere-vertices N] [PLY ...]\n");
      return 2;
    } else {
      files.emplace_back(arg);
    }
  }
  if (poses < 1) poses = 1;
  try {
    for (const auto& file : files) bench_model(ply_model(file), poses);
    if (sphere_vertices > 0 || files.empty()) {
      bench_model(sphere_model(std::max(sphere_vertices, 1000)), poses);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rdpn_bench_metrics: %s\n", e.what());
    return 1;
  }
  return 0;
}
