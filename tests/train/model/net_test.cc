// The network: output shapes and channel counts for the presets and the ablation switches,
// parameter counts and FLOPs, and save/load through an in-memory archive.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstdio>
#include <random>
#include <sstream>

#include "train/data/pose_encoding.h"
#include "train/model/net.h"

namespace rdpn::train {
namespace {

void expect_shapes(const NetOptions& o, int batch) {
  torch::manual_seed(0);
  RdpnNet net(o);
  net->train();
  NetInput input = zero_input(o, batch);
  input.rgb.uniform_();
  input.anchors.uniform_();
  const NetOutput out = net->forward(input);
  const int64_t m = o.output_size();
  EXPECT_EQ(out.mask_out.sizes(), (std::vector<int64_t>{batch, 1, m, m}));
  EXPECT_EQ(out.coordinates.sizes(), (std::vector<int64_t>{batch, 3, m, m}));
  if (o.residual) {
    EXPECT_EQ(out.region_logit.sizes(), (std::vector<int64_t>{batch, o.anchors + 1, m, m}));
  } else {
    EXPECT_FALSE(out.region_logit.defined());
  }
  EXPECT_EQ(out.rot6d.sizes(), (std::vector<int64_t>{batch, 6}));
  EXPECT_EQ(out.site.sizes(), (std::vector<int64_t>{batch, 3}));
}

TEST(Net, ChannelCountsFollowFromKAndTheSwitches) {
  NetOptions o = NetOptions::preset("paper");
  EXPECT_EQ(o.decoder_out_channels(), 1 + 3 + 33);
  EXPECT_EQ(o.pose_in_channels(), 3 + 3 + 32 + 2 + 3);
  o.correspondences = Correspondences::k2d3d;
  EXPECT_EQ(o.pose_in_channels(), 3 + 3 + 32 + 2);
  o.correspondences = Correspondences::k3d3d;
  EXPECT_EQ(o.pose_in_channels(), 3 + 3 + 32 + 3);
  o.residual = false;
  EXPECT_EQ(o.decoder_out_channels(), 4);
  EXPECT_EQ(o.pose_in_channels(), 3 + 3);
  o = NetOptions::preset("paper");
  o.anchors = 64;
  EXPECT_EQ(o.pose_in_channels(), 3 + 3 + 64 + 2 + 3);
}

TEST(Net, ShapesForEverySwitch) {
  NetOptions o = NetOptions::preset("tiny");
  expect_shapes(o, 2);
  o.residual = false;
  expect_shapes(o, 2);
  o = NetOptions::preset("tiny");
  o.correspondences = Correspondences::k2d3d;
  o.anchors = 4;
  o.mask_attention = false;
  expect_shapes(o, 2);
  o.correspondences = Correspondences::k3d3d;
  o.region_attention = false;
  o.backbone_depth = 34;
  o.input_size = 128;
  expect_shapes(o, 1);
}

TEST(Net, MaskMapsFollowTheMaskOutputSwitch) {
  NetOutput out;
  out.mask_out =
      torch::tensor({-2.0f, 0.0f, 1.0f, 3.0f, 5.0f, 5.0f, 7.0f, 9.0f}).view({2, 1, 2, 2});
  set_mask_maps(false, &out);  // the project's: sigmoid for the loss and the probability
  EXPECT_TRUE(torch::equal(out.mask, torch::sigmoid(out.mask_out)));
  EXPECT_TRUE(torch::equal(out.mask_prob, out.mask));
  set_mask_maps(true, &out);  // the official: raw for the loss, min-max per crop for attention
  EXPECT_TRUE(torch::equal(out.mask, out.mask_out));
  const auto expected =
      torch::tensor({0.0f, 0.4f, 0.6f, 1.0f, 0.0f, 0.0f, 0.5f, 1.0f}).view({2, 1, 2, 2});
  EXPECT_TRUE(torch::allclose(out.mask_prob, expected, 0, 1e-6)) << out.mask_prob;
  out.mask_out = torch::full({1, 1, 2, 2}, 0.3f);  // a constant map: 0, not a division by 0
  set_mask_maps(true, &out);
  EXPECT_TRUE(torch::equal(out.mask_prob, torch::zeros({1, 1, 2, 2})));
}

TEST(Net, VisibleDepthMedianReadsOnlyMaskedPixelsWithADepth) {
  // Crop 0: masked z {3, 1, 2, 5} and two masked holes (z 0); a 9 under a 0.5 mask and an
  // unmasked 9 are not read: median 2, the lower middle of 1 2 3 5 (with the holes read it would
  // be 1, with the 0.5 pixel 3). Crop 1: nothing masked has a depth: 0.
  const auto mask = torch::tensor({1.0f, 1.0f, 1.0f, 1.0f, 1.0f, 1.0f, 0.5f, 0.0f,  //
                                   1.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f})
                        .view({2, 1, 2, 4});
  auto xyz = torch::zeros({2, 3, 2, 4});
  xyz.select(1, 2).copy_(torch::tensor({3.0f, 1.0f, 2.0f, 5.0f, 0.0f, 0.0f, 9.0f, 9.0f,  //
                                        0.0f, 7.0f, 7.0f, 7.0f, 7.0f, 7.0f, 7.0f, 7.0f})
                             .view({2, 2, 4}));
  xyz.select(1, 0).fill_(100.0f);  // x and y are not read
  EXPECT_TRUE(torch::equal(visible_depth_median(mask, xyz), torch::tensor({2.0f, 0.0f})))
      << visible_depth_median(mask, xyz);
}

// One crop of rotated_depth_median's analytic scene: object points on the camera-facing half of
// a 60 mm sphere around a point near the origin, seen at pose (r_ego, t_mm) through a crop whose
// zoom gives site_z_per_m; every fifth pixel unmasked with a far depth, one masked hole.
struct RotatedDepthCrop {
  torch::Tensor mask, xyz, coords, rot_allo;
  double site_z;  // the origin's SITE z: t_z (m) * site_z_per_m
};

RotatedDepthCrop rotated_depth_crop(const Eigen::Matrix3d& r_ego, const Eigen::Vector3d& t_mm,
                                    double site_z_per_m, const Eigen::Vector3d& centre,
                                    const Eigen::Vector3d& scale, int m, uint32_t seed) {
  std::mt19937 rng(seed);
  const auto uniform = [&rng] { return 2.0 * rng() / std::mt19937::max() - 1.0; };
  RotatedDepthCrop crop;
  crop.mask = torch::zeros({1, m, m});
  crop.xyz = torch::zeros({3, m, m});
  crop.coords = torch::zeros({3, m, m});
  auto mask = crop.mask.accessor<float, 3>();
  auto xyz = crop.xyz.accessor<float, 3>();
  auto coords = crop.coords.accessor<float, 3>();
  const Eigen::Vector3d core(8, -4, 6);
  for (int i = 0; i < m * m; ++i) {
    const int v = i / m, u = i % m;
    Eigen::Vector3d dir(uniform(), uniform(), uniform());
    dir.normalize();
    if ((r_ego * dir).z() > 0) dir = -dir;  // the half that faces the camera
    const Eigen::Vector3d x = core + 60.0 * dir;
    const Eigen::Vector3d camera = (r_ego * x + t_mm) / 1000.0 * site_z_per_m;
    const bool held = i % 5 != 0;
    mask[0][v][u] = held ? 1.0f : 0.0f;
    for (int c = 0; c < 3; ++c) {
      xyz[c][v][u] = static_cast<float>(held ? camera[c] : 3.0 * camera[c]);
      coords[c][v][u] = static_cast<float>((x[c] - centre[c]) / scale[c]);
    }
    if (i == 7) xyz[2][v][u] = 0.0f;  // a hole under the mask
  }
  crop.rot_allo = torch::zeros({3, 3});
  const Eigen::Matrix3d allo = allocentric_from_egocentric(r_ego, t_mm);
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) crop.rot_allo[a][b] = allo(a, b);
  crop.site_z = t_mm.z() / 1000.0 * site_z_per_m;
  return crop;
}

TEST(Net, RotatedDepthMedianIsTheOriginsDepthOnExactMaps) {
  const Eigen::Vector3d centre(5, 0, 10), scale(120, 100, 80);
  const int m = 16;
  const std::vector<Eigen::Matrix3d> rotations{
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix(),
      Eigen::AngleAxisd(2.4, Eigen::Vector3d(-2, 1, 0.5).normalized()).toRotationMatrix()};
  const std::vector<Eigen::Vector3d> translations{{40, -30, 850}, {-380, 240, 1000}};
  const std::vector<double> per_m{1.6, 0.9};
  std::vector<RotatedDepthCrop> crops;
  for (int b = 0; b < 2; ++b)
    crops.push_back(
        rotated_depth_crop(rotations[b], translations[b], per_m[b], centre, scale, m, 17 + b));
  const auto stack = [&](torch::Tensor RotatedDepthCrop::*member) {
    return torch::stack({crops[0].*member, crops[1].*member});
  };
  const auto frame = torch::tensor({5.0f, 0.0f, 10.0f, 120.0f, 100.0f, 80.0f}).repeat({2, 1});
  const auto site_z_per_m = torch::tensor({1.6f, 0.9f});
  const auto mask = stack(&RotatedDepthCrop::mask), xyz = stack(&RotatedDepthCrop::xyz);
  const auto coords = stack(&RotatedDepthCrop::coords);
  const auto rot_allo = stack(&RotatedDepthCrop::rot_allo);
  const auto rotated = rotated_depth_median(mask, xyz, coords, frame, site_z_per_m, rot_allo);
  const auto visible = visible_depth_median(mask, xyz);
  // The wrong conventions make it fail: the rotation transposed, and the egocentric rotation
  // passed where the allocentric one belongs.
  const auto transposed = rotated_depth_median(mask, xyz, coords, frame, site_z_per_m,
                                               rot_allo.transpose(1, 2).contiguous());
  auto r_ego = torch::zeros({2, 3, 3});
  for (int b = 0; b < 2; ++b)
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) r_ego[b][i][j] = rotations[b](i, j);
  const auto egocentric = rotated_depth_median(mask, xyz, coords, frame, site_z_per_m, r_ego);
  for (int b = 0; b < 2; ++b) {
    // Errors in mm of depth: SITE z / site_z_per_m * 1000.
    const auto mm = [&](const torch::Tensor& z) {
      return (z[b].item<double>() - crops[b].site_z) / per_m[b] * 1000.0;
    };
    EXPECT_LT(std::abs(mm(rotated)), 0.5) << "crop " << b << ": " << mm(rotated) << " mm";
    // The visible surface lies about 30 mm in front of the origin: the unrotated median is off.
    EXPECT_GT(std::abs(mm(visible)), 15.0) << "crop " << b << ": " << mm(visible) << " mm";
    EXPECT_GT(std::abs(mm(transposed)), 5.0) << "crop " << b << ": " << mm(transposed) << " mm";
    // Crop 1 is 24 deg off the optical axis, where the allocentric conversion matters.
    if (b == 1) {
      EXPECT_GT(std::abs(mm(egocentric)), 1.5) << "crop " << b << ": " << mm(egocentric) << " mm";
    }
    std::printf(
        "crop %d: depth error %.2f mm rotated, %.2f unrotated, %.2f transposed, %.2f "
        "egocentric\n",
        b, mm(rotated), mm(visible), mm(transposed), mm(egocentric));
  }
}

TEST(Net, SiteZFromDepthAddsTheVisibleMedianToTheRegressedZAlone) {
  NetOptions o = NetOptions::preset("tiny");
  const int64_t m = o.output_size();
  NetInput input = zero_input(o, 2);
  torch::manual_seed(5);
  input.uv.uniform_();
  input.anchors.uniform_();
  input.xyz_out.uniform_(0.5, 2.0);
  PoseMaps maps;
  maps.mask = (torch::rand({2, 1, m, m}) > 0.6).to(torch::kFloat32);
  maps.coordinates = torch::rand({2, 3, m, m});
  maps.region_prob = torch::softmax(torch::randn({2, o.anchors, m, m}), 1);
  input.coord_frame.uniform_(10.0, 100.0);
  input.site_z_per_m.uniform_(0.5, 2.0);
  const auto predict = [&](bool from_depth, bool rotated = false) {
    o.site_z_from_depth = from_depth;
    o.site_z_rotated = rotated;
    torch::manual_seed(11);  // the same weights for both
    RdpnNet net(o);
    net->eval();
    NetOutput out;
    net->predict_pose(maps, input, &out);
    return out;
  };
  const NetOutput regressed = predict(false), from_depth = predict(true);
  const auto median = visible_depth_median(maps.mask, input.xyz_out);
  ASSERT_GT(median.min().item<float>(), 0.5f);
  EXPECT_TRUE(torch::equal(from_depth.rot6d, regressed.rot6d));
  EXPECT_TRUE(torch::equal(from_depth.site.slice(1, 0, 2), regressed.site.slice(1, 0, 2)));
  EXPECT_TRUE(
      torch::allclose(from_depth.site.select(1, 2), regressed.site.select(1, 2) + median, 0, 1e-6))
      << from_depth.site << regressed.site << median;
  // input_depth_rotated: the median of the depths moved by the head's own rotation, read off the
  // object coordinates of the argmax anchor plus the residual.
  const NetOutput rotated = predict(true, true);
  const auto index = maps.region_prob.argmax(1).view({2, m * m, 1}).expand({2, m * m, 3});
  const auto anchor_xyz = input.anchors.gather(1, index).permute({0, 2, 1}).reshape({2, 3, m, m});
  const auto rotated_median =
      rotated_depth_median(maps.mask, input.xyz_out, anchor_xyz + maps.coordinates,
                           input.coord_frame, input.site_z_per_m, rotation_from_6d(rotated.rot6d));
  EXPECT_FALSE(torch::allclose(rotated_median, median, 0, 1e-3)) << rotated_median << median;
  EXPECT_TRUE(torch::equal(rotated.rot6d, regressed.rot6d));
  EXPECT_TRUE(torch::allclose(rotated.site.select(1, 2),
                              regressed.site.select(1, 2) + rotated_median, 0, 1e-5))
      << rotated.site << regressed.site << rotated_median;
}

TEST(Net, PresetSizes) {
  // The figures quoted in train/README.md.
  for (const char* name : {"paper", "cpu"}) {
    RdpnNet net(NetOptions::preset(name));
    const double params = parameter_count(net) / 1e6, gflops = forward_flops(net) / 1e9;
    std::printf("%s: %.2f M parameters, %.2f GFLOPs per sample\n", name, params, gflops);
    EXPECT_GT(params, 10.0);
    EXPECT_GT(gflops, 1.0);
  }
  // The decoder's 3x3 convolutions dominate: six 256 -> 256 convs at 64 x 64 alone are
  // 6 x 2 x 256 x 256 x 9 x 4096 = 29 GFLOPs at input 256.
  RdpnNet paper(NetOptions::preset("paper"));
  EXPECT_GT(forward_flops(paper), 29e9);
}

TEST(Net, SaveThenLoadGivesIdenticalOutputs) {
  torch::manual_seed(3);
  const NetOptions o = NetOptions::preset("tiny");
  RdpnNet a(o);
  // Move the BatchNorm statistics away from their defaults first.
  NetInput input = zero_input(o, 2);
  input.rgb.uniform_();
  input.xyz_fuse.uniform_();
  input.anchors.uniform_();
  a->train();
  a->forward(input);
  a->eval();
  torch::NoGradGuard no_grad;
  const NetOutput expected = a->forward(input);
  std::stringstream stream;
  {
    torch::serialize::OutputArchive archive;
    a->save(archive);
    archive.save_to(stream);
  }
  torch::manual_seed(99);
  RdpnNet b(o);
  torch::serialize::InputArchive archive;
  archive.load_from(stream);
  b->load(archive);
  b->eval();
  const NetOutput got = b->forward(input);
  EXPECT_TRUE(torch::equal(got.rot6d, expected.rot6d));
  EXPECT_TRUE(torch::equal(got.site, expected.site));
  EXPECT_TRUE(torch::equal(got.region_logit, expected.region_logit));
  EXPECT_TRUE(torch::equal(got.coordinates, expected.coordinates));
}

}  // namespace
}  // namespace rdpn::train
