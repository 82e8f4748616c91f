// Checkpoints: a corrupt tensor is an error on load, and a killed run's temporaries are removed.
#include "train/training/checkpoint.h"

#include <gtest/gtest.h>

#include <fstream>
#include <iterator>

#include "render/util/error.h"
#include "tests/train/test_data.h"
#include "train/model/net.h"
#include "train/training/optimizer.h"

namespace rdpn::train {
namespace {
namespace fs = std::filesystem;

std::string read_bytes(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

TEST(Checkpoint, AFlippedByteInsideATensorIsAnError) {
  const fs::path dir = test::fresh_dir();
  const fs::path file = dir / "checkpoint.pt";
  torch::manual_seed(3);
  RdpnNet net(NetOptions::preset("tiny"));
  // A pattern that can be found in the file: the first parameter, all 1234.5.
  torch::Tensor first = net->parameters().front();
  {
    torch::NoGradGuard no_grad;
    first.fill_(1234.5f);
  }
  Optimizer optimizer(net->parameters(), OptimizerOptions{});
  CheckpointInfo info;
  info.step = 7;
  save_checkpoint(file, net, optimizer, info);

  RdpnNet intact(NetOptions::preset("tiny"));
  EXPECT_EQ(load_checkpoint(file, intact, nullptr).step, 7);

  std::string bytes = read_bytes(file);
  const float value = 1234.5f;
  const std::string pattern(reinterpret_cast<const char*>(&value), sizeof(value));
  const size_t at = bytes.find(pattern + pattern + pattern + pattern);
  ASSERT_NE(at, std::string::npos) << "the parameter's bytes are stored as they are";
  bytes[at + 2] ^= 0x10;  // 1234.5 becomes another finite float
  std::ofstream(file, std::ios::binary | std::ios::trunc) << bytes;

  RdpnNet corrupt(NetOptions::preset("tiny"));
  try {
    load_checkpoint(file, corrupt, nullptr);
    ADD_FAILURE() << "a corrupt checkpoint loaded";
  } catch (const Error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("checkpoint.pt"), std::string::npos) << message;
    EXPECT_NE(message.find("model_checksum"), std::string::npos) << message;
    EXPECT_NE(message.find("corrupt"), std::string::npos) << message;
  }
}

TEST(Checkpoint, StaleTemporariesOfAKilledRunAreRemoved) {
  const fs::path dir = test::fresh_dir();
  std::ofstream(dir / ".tmp-4242-checkpoint.pt") << "partial";
  std::ofstream(dir / "log.csv") << "step\n";
  remove_stale_checkpoint_temporaries(dir);
  EXPECT_FALSE(fs::exists(dir / ".tmp-4242-checkpoint.pt"));
  EXPECT_TRUE(fs::exists(dir / "log.csv"));
}

}  // namespace
}  // namespace rdpn::train
