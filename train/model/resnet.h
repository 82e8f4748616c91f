#pragma once
// ResNet-18 / ResNet-34 encoder (He et al. 2016, basic blocks), written here because no
// pretrained weights exist on these machines: trained from scratch. Input [B, 3, n, n], output
// [B, 8 w, n/32, n/32] with w the first stage's width (64 in ResNet).
#include <torch/torch.h>

namespace rdpn::train {

class BasicBlockImpl : public torch::nn::Module {
 public:
  BasicBlockImpl(int in_channels, int channels, int stride);
  torch::Tensor forward(const torch::Tensor& x);

 private:
  torch::nn::Conv2d conv1_{nullptr}, conv2_{nullptr}, down_conv_{nullptr};
  torch::nn::BatchNorm2d bn1_{nullptr}, bn2_{nullptr}, down_bn_{nullptr};
};
TORCH_MODULE(BasicBlock);

class ResNetEncoderImpl : public torch::nn::Module {
 public:
  /// depth 18 or 34; throws rdpn::Error otherwise.
  ResNetEncoderImpl(int depth, int width);
  torch::Tensor forward(const torch::Tensor& x);
  int out_channels() const { return out_channels_; }

 private:
  torch::nn::Conv2d stem_conv_{nullptr};
  torch::nn::BatchNorm2d stem_bn_{nullptr};
  std::vector<BasicBlock> blocks_;
  int out_channels_ = 0;
};
TORCH_MODULE(ResNetEncoder);

}  // namespace rdpn::train
