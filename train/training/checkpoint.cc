#include "train/training/checkpoint.h"

#include <sstream>
#include <stdexcept>

#include "render/util/atomic_file.h"
#include "render/util/error.h"
#include "train/training/tensor_checksum.h"

namespace rdpn::train {
namespace fs = std::filesystem;

void save_checkpoint(const fs::path& file, RdpnNet& net, const Optimizer& optimizer,
                     const CheckpointInfo& info) {
  torch::serialize::OutputArchive archive;
  torch::serialize::OutputArchive model;
  net->save(model);
  archive.write("model", model);
  optimizer.save(archive);
  archive.write("step", c10::IValue(info.step));
  archive.write("config", c10::IValue(info.config_yaml));
  archive.write("anchors_hash", c10::IValue(std::to_string(info.anchors_hash)));
  archive.write("models_hash", c10::IValue(std::to_string(info.models_hash)));
  std::string ids;
  for (const int id : info.obj_ids) ids += (ids.empty() ? "" : " ") + std::to_string(id);
  archive.write("obj_ids", c10::IValue(ids));
  archive.write("world_size", c10::IValue(static_cast<int64_t>(info.world_size)));
  archive.write("model_checksum", c10::IValue(std::to_string(module_checksum(*net))));
  archive.write("optimizer_checksum", c10::IValue(std::to_string(optimizer.checksum())));
  // Serialised in memory first: LibTorch's file writer aborts the process when the disk fills;
  // write_file_atomic reports it as an error and removes the partial temporary file.
  std::ostringstream bytes;
  archive.save_to(bytes);
  write_file_atomic(file, bytes.str());
}

void remove_stale_checkpoint_temporaries(const fs::path& dir) {
  std::error_code error;
  for (const auto& entry : fs::directory_iterator(dir, error)) {
    const std::string name = entry.path().filename().string();
    const bool temporary = name.rfind(".tmp-", 0) == 0 && name.size() > 14 &&
                           name.compare(name.size() - 14, 14, "-checkpoint.pt") == 0;
    if (temporary) fs::remove(entry.path(), error);
  }
}

namespace {

torch::serialize::InputArchive open(const fs::path& file) {
  if (!fs::exists(file)) throw_input_error(file.string(), "", "a checkpoint", "no such file");
  torch::serialize::InputArchive archive;
  try {
    archive.load_from(file.string());
  } catch (const c10::Error& e) {
    throw_input_error(file.string(), "", "a LibTorch checkpoint", e.what_without_backtrace());
  } catch (const std::exception& e) {
    // LibTorch's TorchScript importer reports a damaged code/ entry with torch::jit::ErrorReport,
    // which is no c10::Error.
    throw_input_error(file.string(), "", "a LibTorch checkpoint", e.what());
  }
  return archive;
}

CheckpointInfo read_info(torch::serialize::InputArchive& archive, const fs::path& file) {
  CheckpointInfo info;
  try {
    c10::IValue value;
    archive.read("step", value);
    info.step = value.toInt();
    archive.read("config", value);
    info.config_yaml = value.toStringRef();
    archive.read("anchors_hash", value);
    info.anchors_hash = std::stoull(value.toStringRef());
    archive.read("models_hash", value);
    info.models_hash = std::stoull(value.toStringRef());
    if (archive.try_read("obj_ids", value)) {
      std::istringstream ids(value.toStringRef());
      for (int id = 0; ids >> id;) info.obj_ids.push_back(id);
    }
    if (archive.try_read("world_size", value)) info.world_size = static_cast<int>(value.toInt());
  } catch (const c10::Error& e) {
    throw_input_error(file.string(), "metadata", "step, config and hashes",
                      e.what_without_backtrace());
  } catch (const std::runtime_error& e) {  // torch::jit::ObjectAttributeError: an entry missing
    throw_input_error(file.string(), "metadata", "step, config and hashes", e.what());
  } catch (const std::invalid_argument& e) {  // std::stoull of a hash that is no number
    throw_input_error(file.string(), "metadata", "step, config and hashes (decimal numbers)",
                      e.what());
  } catch (const std::out_of_range& e) {  // or one over 64 bits
    throw_input_error(file.string(), "metadata", "step, config and hashes (decimal numbers)",
                      e.what());
  }
  return info;
}

// The tensors as loaded must be the tensors as saved: a flipped byte is an error, not a model.
void check_checksum(const fs::path& file, const char* key, const c10::IValue& saved,
                    uint64_t loaded) {
  const std::string expected = saved.isString() ? saved.toStringRef() : std::string("?");
  if (expected != std::to_string(loaded)) {
    throw_input_error(file.string(), key,
                      "the checksum written with the checkpoint (" + expected + ")",
                      std::to_string(loaded) + ": its tensors are corrupt");
  }
}

}  // namespace

CheckpointInfo read_checkpoint_info(const fs::path& file) {
  auto archive = open(file);
  return read_info(archive, file);
}

CheckpointInfo load_checkpoint(const fs::path& file, RdpnNet& net, Optimizer* optimizer) {
  auto archive = open(file);
  const CheckpointInfo info = read_info(archive, file);
  try {
    torch::serialize::InputArchive model;
    archive.read("model", model);
    net->load(model);
    if (optimizer) optimizer->load(archive);
  } catch (const Error&) {
    throw;
  } catch (const c10::Error& e) {
    throw_input_error(file.string(), "model", "tensors that fit this network",
                      e.what_without_backtrace());
  } catch (const std::runtime_error& e) {  // torch::jit::ObjectAttributeError: an entry missing
    throw_input_error(file.string(), "model", "tensors that fit this network", e.what());
  }
  // Checkpoints written before the checksums have none: nothing to compare.
  c10::IValue saved;
  if (archive.try_read("model_checksum", saved)) {
    check_checksum(file, "model_checksum", saved, module_checksum(*net));
  }
  if (optimizer && archive.try_read("optimizer_checksum", saved)) {
    check_checksum(file, "optimizer_checksum", saved, optimizer->checksum());
  }
  return info;
}

}  // namespace rdpn::train
