// Writes the seed corpus of fuzz_checkpoint (tests/fuzz/corpus/checkpoint/) into the folder given
// as the only argument: small archives in the layout save_checkpoint writes (metadata, a "model"
// archive, checksums) but with few tensors, so they stay a few KB. Run once by hand:
//   build-fuzz/tests/fuzz/rdpn_fuzz_checkpoint_seeds tests/fuzz/corpus/checkpoint
#include <torch/torch.h>

#include <cstdio>
#include <filesystem>
#include <string>

namespace {

void write_archive(const std::filesystem::path& file, bool with_model, bool with_tensor,
                   const std::string& anchors_hash = "12345") {
  torch::serialize::OutputArchive archive;
  if (with_model) {
    torch::serialize::OutputArchive model;
    if (with_tensor) model.write("pose_head.fc.weight", torch::ones({2, 3}));
    archive.write("model", model);
  }
  archive.write("step", c10::IValue(int64_t{7}));
  archive.write("config", c10::IValue(std::string("train:\n  steps: 7\n")));
  archive.write("anchors_hash", c10::IValue(anchors_hash));
  archive.write("models_hash", c10::IValue(std::string("678")));
  archive.write("obj_ids", c10::IValue(std::string("1 5 8")));
  archive.write("model_checksum", c10::IValue(std::string("0")));
  archive.write("optimizer/step", c10::IValue(int64_t{7}));
  archive.save_to(file.string());
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s DIR\n", argv[0]);
    return 2;
  }
  const std::filesystem::path dir = argv[1];
  std::filesystem::create_directories(dir);
  write_archive(dir / "metadata_only.pt", false, false);
  write_archive(dir / "empty_model.pt", true, false);
  write_archive(dir / "one_tensor.pt", true, true);
  // Once a crash (std::invalid_argument escaped read_checkpoint_info): a hash that is no number.
  write_archive(dir / "hash_not_a_number.pt", false, false, "none");
  return 0;
}
