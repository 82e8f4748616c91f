#include "tests/train/test_data.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>

#include "render/util/error.h"

namespace rdpn::train::test {
namespace fs = std::filesystem;

namespace {
void run(const std::string& command) {
  if (std::system((command + " > /dev/null 2>&1").c_str()) != 0)
    throw std::runtime_error("failed: " + command);
}
}  // namespace

fs::path tiny_dataset() {
  const fs::path dir =
      fs::temp_directory_path() /
      ("rdpn-train-test-data-" +
       std::to_string(std::hash<std::string>()(RDPN_SOURCE_DIR RDPN_RENDER_BINARY "k8")));
  if (fs::exists(dir / "train_synt" / "000000" / "scene_gt_info.json")) return dir;
  // Render into a private folder, then rename: concurrent test processes never see a partial one.
  const fs::path staging = dir.string() + ".tmp-" + std::to_string(::getpid());
  fs::remove_all(staging);
  const std::string binary = RDPN_RENDER_BINARY, source = RDPN_SOURCE_DIR;
  // K = 8, the tiny preset's: anchors.json is the one source of K.
  run(binary + " models --in " + source + "/assets --symmetries " + source +
      "/assets/symmetries.json --anchors 8 --out " + (staging / "models").string());
  run(binary + " scenes --models " + (staging / "models").string() + " --out " + staging.string() +
      " --scenes 1 --views 3 --seed 7");
  std::error_code error;
  fs::rename(staging, dir, error);
  if (error) fs::remove_all(staging);  // another process won the race
  return dir;
}

fs::path fresh_dir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = "rdpn-train-test-" + std::to_string(::getpid());
  if (info) name += std::string("-") + info->test_suite_name() + "-" + info->name();
  for (char& c : name)
    if (c == '/') c = '_';
  const fs::path dir = fs::temp_directory_path() / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

TrainConfig tiny_config(const fs::path& out) {
  const fs::path data = tiny_dataset();
  const std::string yaml =
      "data: {splits: [" + (data / "train_synt").string() +
      "], max_instances: 4}\n"
      "augment: {enabled: false}\n"
      "zoom: {scale_jitter: 0, shift_jitter: 0}\n"
      "model: {preset: tiny}\n"
      "loss: {pm_points: 200}\n"
      "optim: {name: adam, lr: 0.002, beta1: 0.9, eps: 1.0e-8, warmup_steps: 0, "
      "anneal_point: 1.0}\n"
      "train: {steps: 10, batch_size: 4, threads: 1, loader_threads: 1, "
      "log_every: 1, checkpoint_every: 5, out: " +
      out.string() + "}\n";
  return parse_config(yaml, "tiny_config");
}

}  // namespace rdpn::train::test
