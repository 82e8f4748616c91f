// libFuzzer target: the checkpoint reader (train/training/checkpoint.h) on archives that LibTorch
// itself wrote, with fuzzed contents: the fuzzer's bytes choose each entry save_checkpoint writes
// (step, config, hashes, obj_ids, checksums: present or not, of the right type or another, any
// text) and the model and optimiser state (the network's own, or tensors of the wrong shape,
// type or name, or none). The archive is written with torch::serialize::OutputArchive, then read
// once, by the reader the fuzzer's bytes pick: read_checkpoint_info, or load_checkpoint
// without or with the optimiser into a "tiny" network, as `rdpn-train eval` and a resumed
// `rdpn-train fit` read it. It exercises the project's checks of a checkpoint's contents, which
// raw bytes (fuzz_checkpoint) rarely reach through LibTorch's zip and TorchScript layers.
// Expected: the checkpoint or rdpn::Error. One archive written and one read per input: LibTorch's
// archives, not the checks, are the cost of an input (tests/fuzz/README.md).
#include <torch/torch.h>

#include <fuzzer/FuzzedDataProvider.h>

#include <string>
#include <vector>

#include "tests/fuzz/fuzz_common.h"
#include "train/model/net.h"
#include "train/training/checkpoint.h"
#include "train/training/optimizer.h"
#include "train/training/tensor_checksum.h"

namespace {

using rdpn::train::Optimizer;
using rdpn::train::RdpnNet;

// An IValue of the kind the fuzzer picks: the expected string, another string, an int, a double
// or a bool.
c10::IValue fuzzed_value(FuzzedDataProvider& in, const std::string& expected) {
  switch (in.ConsumeIntegralInRange(0, 4)) {
    case 0:
      return c10::IValue(expected);
    case 1:
      return c10::IValue(in.ConsumeRandomLengthString(32));
    case 2:
      return c10::IValue(in.ConsumeIntegral<int64_t>());
    case 3:
      return c10::IValue(in.ConsumeFloatingPoint<double>());
    default:
      return c10::IValue(in.ConsumeBool());
  }
}

// A small tensor of the fuzzer's shape (0 to 3 dimensions of 0 to 3) and type.
torch::Tensor fuzzed_tensor(FuzzedDataProvider& in) {
  std::vector<int64_t> sizes(in.ConsumeIntegralInRange(0, 3));
  for (int64_t& size : sizes) size = in.ConsumeIntegralInRange(0, 3);
  const auto type = in.ConsumeBool() ? torch::kFloat : torch::kLong;
  return torch::full(sizes, in.ConsumeIntegralInRange(-3, 3), torch::TensorOptions(type));
}

// The network's tensors (parameters, then buffers) as first built, and a way back to them: every
// input starts from them, so that "the network's own tensors" and their checksum stay valid
// whatever an earlier input loaded. Copying them back costs a fraction of reading an archive.
class InitialState {
 public:
  explicit InitialState(RdpnNet& net) : net_(net) {
    for (const auto& tensor : tensors()) saved_.push_back(tensor.detach().clone());
  }
  void restore() {
    torch::NoGradGuard no_grad;
    const auto current = tensors();
    for (size_t i = 0; i < current.size(); ++i) current[i].copy_(saved_[i]);
  }

 private:
  std::vector<torch::Tensor> tensors() const {
    std::vector<torch::Tensor> all = net_->parameters();
    for (const auto& buffer : net_->buffers()) all.push_back(buffer);
    return all;
  }
  RdpnNet& net_;
  std::vector<torch::Tensor> saved_;
};

// Which reader one input goes to.
enum class Reader { kInfo, kModel, kModelAndOptimizer };

void write_entry(torch::serialize::OutputArchive& archive, FuzzedDataProvider& in,
                 const std::string& key, const std::string& expected) {
  if (in.ConsumeIntegralInRange(0, 7) != 0) archive.write(key, fuzzed_value(in, expected));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static RdpnNet net = [] {
    torch::set_num_threads(1);
    torch::manual_seed(1);
    return RdpnNet(rdpn::train::NetOptions::preset("tiny"));
  }();
  static Optimizer optimizer(net->parameters(), rdpn::train::OptimizerOptions{});
  static InitialState initial(net);
  static const std::string model_checksum = std::to_string(rdpn::train::module_checksum(*net));
  static const std::string optimizer_checksum = std::to_string(optimizer.checksum());

  FuzzedDataProvider in(data, size);
  const auto reader = static_cast<Reader>(in.ConsumeIntegralInRange(0, 2));
  torch::serialize::OutputArchive archive;
  write_entry(archive, in, "step", "7");
  write_entry(archive, in, "config", "train:\n  steps: 7\n");
  write_entry(archive, in, "anchors_hash", "12345");
  write_entry(archive, in, "models_hash", "678");
  write_entry(archive, in, "obj_ids", "1 5 8");
  write_entry(archive, in, "model_checksum", model_checksum);
  write_entry(archive, in, "optimizer_checksum", optimizer_checksum);
  switch (in.ConsumeIntegralInRange(0, 3)) {
    case 0: {  // the network's own state
      torch::serialize::OutputArchive model;
      net->save(model);
      archive.write("model", model);
      break;
    }
    case 1: {  // a few fuzzed tensors under parameter names or others
      torch::serialize::OutputArchive model;
      const auto parameters = net->named_parameters();
      for (int i = in.ConsumeIntegralInRange(0, 4); i > 0; --i) {
        const std::string name =
            in.ConsumeBool()
                ? parameters[in.ConsumeIntegralInRange<size_t>(0, parameters.size() - 1)].key()
                : in.ConsumeRandomLengthString(16);
        model.write(name, fuzzed_tensor(in));
      }
      archive.write("model", model);
      break;
    }
    case 2:  // "model" of another kind than an archive
      archive.write("model", fuzzed_tensor(in));
      break;
    default:  // none
      break;
  }
  switch (in.ConsumeIntegralInRange(0, 2)) {
    case 0:
      optimizer.save(archive);
      break;
    case 1:
      archive.write("optimizer/step", fuzzed_tensor(in));
      break;
    default:
      break;
  }
  // Straight to the file: through a string stream, the archive's bytes were copied three times.
  const auto file = rdpn::fuzz::scratch_dir() / "checkpoint.pt";
  archive.save_to(file.string());
  switch (reader) {
    case Reader::kInfo:
      rdpn::fuzz::expect_ok_or_error([&] { rdpn::train::read_checkpoint_info(file); });
      break;
    case Reader::kModel:
      rdpn::fuzz::expect_ok_or_error([&] { rdpn::train::load_checkpoint(file, net, nullptr); });
      initial.restore();
      break;
    case Reader::kModelAndOptimizer:
      rdpn::fuzz::expect_ok_or_error([&] { rdpn::train::load_checkpoint(file, net, &optimizer); });
      initial.restore();
      break;
  }
  return 0;
}
