#include "train/model/resnet.h"

#include "render/util/error.h"
#include "train/model/flops.h"

namespace rdpn::train {
namespace nn = torch::nn;

BasicBlockImpl::BasicBlockImpl(int in_channels, int channels, int stride) {
  conv1_ = register_module(
      "conv1",
      nn::Conv2d(
          nn::Conv2dOptions(in_channels, channels, 3).stride(stride).padding(1).bias(false)));
  bn1_ = register_module("bn1", nn::BatchNorm2d(channels));
  conv2_ = register_module(
      "conv2", nn::Conv2d(nn::Conv2dOptions(channels, channels, 3).padding(1).bias(false)));
  bn2_ = register_module("bn2", nn::BatchNorm2d(channels));
  if (stride != 1 || in_channels != channels) {
    down_conv_ = register_module(
        "down_conv",
        nn::Conv2d(nn::Conv2dOptions(in_channels, channels, 1).stride(stride).bias(false)));
    down_bn_ = register_module("down_bn", nn::BatchNorm2d(channels));
  }
}

torch::Tensor BasicBlockImpl::forward(const torch::Tensor& x) {
  auto y = torch::relu(bn1_(counted(conv1_, x)));
  y = bn2_(counted(conv2_, y));
  const auto shortcut = down_conv_ ? down_bn_(counted(down_conv_, x)) : x;
  return torch::relu(y + shortcut);
}

ResNetEncoderImpl::ResNetEncoderImpl(int depth, int width) {
  std::vector<int> blocks_per_stage;
  if (depth == 18) {
    blocks_per_stage = {2, 2, 2, 2};
  } else if (depth == 34) {
    blocks_per_stage = {3, 4, 6, 3};
  } else {
    throw_input_error("", "model.backbone_depth", "18 or 34", std::to_string(depth));
  }
  stem_conv_ = register_module(
      "stem_conv", nn::Conv2d(nn::Conv2dOptions(3, width, 7).stride(2).padding(3).bias(false)));
  stem_bn_ = register_module("stem_bn", nn::BatchNorm2d(width));
  int in_channels = width;
  for (int stage = 0; stage < 4; ++stage) {
    const int channels = width << stage;
    for (int b = 0; b < blocks_per_stage[stage]; ++b) {
      const int stride = (stage > 0 && b == 0) ? 2 : 1;
      blocks_.push_back(
          register_module("layer" + std::to_string(stage + 1) + "_" + std::to_string(b),
                          BasicBlock(in_channels, channels, stride)));
      in_channels = channels;
    }
  }
  out_channels_ = in_channels;
}

torch::Tensor ResNetEncoderImpl::forward(const torch::Tensor& x) {
  auto y = torch::relu(stem_bn_(counted(stem_conv_, x)));
  y = torch::max_pool2d(y, 3, 2, 1);
  for (auto& block : blocks_) y = block(y);
  return y;
}

}  // namespace rdpn::train
