#include "train/training/checkpoint.h"

#include <sstream>

#include "render/util/atomic_file.h"
#include "render/util/error.h"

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
  write_atomic_with(file, [&](const fs::path& temporary) { archive.save_to(temporary.string()); });
}

namespace {

torch::serialize::InputArchive open(const fs::path& file) {
  if (!fs::exists(file)) throw_input_error(file.string(), "", "a checkpoint", "no such file");
  torch::serialize::InputArchive archive;
  try {
    archive.load_from(file.string());
  } catch (const c10::Error& e) {
    throw_input_error(file.string(), "", "a LibTorch checkpoint", e.what_without_backtrace());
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
  } catch (const c10::Error& e) {
    throw_input_error(file.string(), "metadata", "step, config and hashes",
                      e.what_without_backtrace());
  }
  return info;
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
  } catch (const c10::Error& e) {
    throw_input_error(file.string(), "model", "tensors that fit this network",
                      e.what_without_backtrace());
  }
  return info;
}

}  // namespace rdpn::train
