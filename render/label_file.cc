#include "render/label_file.h"

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfOutputFile.h>

#include <array>
#include <exception>
#include <string>
#include <system_error>
#include <type_traits>

#include "render/atomic_file.h"
#include "render/error.h"

namespace rdpn {
namespace fs = std::filesystem;

namespace {

struct ChannelSpec {
  const char* name;
  Imf::PixelType type;
};

// The channels of a label file, in the order of LabelImage's maps (label_file.h).
constexpr std::array<ChannelSpec, 9> kChannels{{
    {"instance", Imf::UINT},
    {"depth", Imf::FLOAT},
    {"obj.X", Imf::FLOAT},
    {"obj.Y", Imf::FLOAT},
    {"obj.Z", Imf::FLOAT},
    {"region", Imf::UINT},
    {"residual.X", Imf::FLOAT},
    {"residual.Y", Imf::FLOAT},
    {"residual.Z", Imf::FLOAT},
}};

const char* type_name(Imf::PixelType type) {
  switch (type) {
    case Imf::UINT:
      return "UINT";
    case Imf::HALF:
      return "HALF";
    case Imf::FLOAT:
      return "FLOAT";
    default:
      return "an unknown pixel type";
  }
}

/// Pointer to the first element of the map of channel `index` (kChannels order).
template <typename Labels>
auto* channel_data(Labels& labels, size_t index) {
  using Float = std::conditional_t<std::is_const_v<Labels>, const float, float>;
  using Uint = std::conditional_t<std::is_const_v<Labels>, const uint32_t, uint32_t>;
  using Byte = std::conditional_t<std::is_const_v<Labels>, const char, char>;
  Float* floats[] = {nullptr,
                     labels.depth_mm.data(),
                     labels.obj_x.data(),
                     labels.obj_y.data(),
                     labels.obj_z.data(),
                     nullptr,
                     labels.res_x.data(),
                     labels.res_y.data(),
                     labels.res_z.data()};
  Uint* uints[] = {labels.instance.data(), nullptr, nullptr, nullptr, nullptr,
                   labels.region.data(),   nullptr, nullptr, nullptr};
  return floats[index] ? reinterpret_cast<Byte*>(floats[index])
                       : reinterpret_cast<Byte*>(uints[index]);
}

Imf::FrameBuffer frame_buffer(char* const* bases, int width) {
  Imf::FrameBuffer buffer;
  for (size_t i = 0; i < kChannels.size(); ++i) {
    constexpr size_t kStride = sizeof(float);
    static_assert(sizeof(float) == sizeof(uint32_t));
    buffer.insert(kChannels[i].name, Imf::Slice(kChannels[i].type, bases[i], kStride,
                                                kStride * static_cast<size_t>(width)));
  }
  return buffer;
}

void check_sizes(const LabelImage& labels) {
  const size_t n = labels.pixel_count();
  RDPN_CHECK(labels.width > 0 && labels.height > 0)
      << "label image of " << labels.width << " x " << labels.height;
  for (const auto* map : {&labels.depth_mm, &labels.obj_x, &labels.obj_y, &labels.obj_z,
                          &labels.res_x, &labels.res_y, &labels.res_z}) {
    RDPN_CHECK(map->size() == n) << "a float map has " << map->size() << " pixels, not " << n;
  }
  for (const auto* map : {&labels.instance, &labels.region}) {
    RDPN_CHECK(map->size() == n) << "a uint map has " << map->size() << " pixels, not " << n;
  }
}

}  // namespace

void LabelImage::resize(int w, int h) {
  RDPN_CHECK(w >= 0 && h >= 0) << "label image of " << w << " x " << h;
  width = w;
  height = h;
  const size_t n = pixel_count();
  instance.assign(n, 0);
  region.assign(n, 0);
  for (std::vector<float>* map : {&depth_mm, &obj_x, &obj_y, &obj_z, &res_x, &res_y, &res_z}) {
    map->assign(n, 0.0f);
  }
}

void write_label_exr(const fs::path& file, const LabelImage& labels) {
  check_sizes(labels);
  write_atomic_with(file, [&](const fs::path& temporary) {
    try {
      // The default header holds only the windows, pixel aspect ratio, screen window, line
      // order, compression and channels: no time stamps, so equal labels give equal bytes.
      Imf::Header header(labels.width, labels.height);
      header.compression() = Imf::ZIP_COMPRESSION;
      header.lineOrder() = Imf::INCREASING_Y;
      std::array<char*, kChannels.size()> bases{};
      for (size_t i = 0; i < kChannels.size(); ++i) {
        header.channels().insert(kChannels[i].name, Imf::Channel(kChannels[i].type));
        // OpenEXR's Slice takes a non-const pointer even for writing; it only reads here.
        bases[i] = const_cast<char*>(channel_data(labels, i));
      }
      Imf::OutputFile out(temporary.c_str(), header);
      out.setFrameBuffer(frame_buffer(bases.data(), labels.width));
      out.writePixels(labels.height);
    } catch (const Error&) {
      throw;
    } catch (const std::exception& error) {
      throw_input_error(file.string(), "", "a writable OpenEXR file", error.what());
    }
  });
}

LabelImage read_label_exr(const fs::path& file) {
  return read_label_exr(file, -1, -1);
}

LabelImage read_label_exr(const fs::path& file, int expected_width, int expected_height) {
  const std::string where = file.string();
  std::error_code error;
  if (!fs::is_regular_file(file, error)) {
    throw_input_error(where, "", "a label file (OpenEXR)",
                      fs::exists(file, error) ? "not a regular file" : "no such file");
  }
  LabelImage labels;
  try {
    Imf::InputFile in(file.c_str());
    const Imf::Header& header = in.header();
    const Imath::Box2i& data = header.dataWindow();
    const Imath::Box2i& display = header.displayWindow();
    const int width = data.max.x - data.min.x + 1;
    const int height = data.max.y - data.min.y + 1;
    if (data.min.x != 0 || data.min.y != 0 || data != display) {
      throw_input_error(
          where, "dataWindow", "a data window equal to the display window, starting at (0, 0)",
          "(" + std::to_string(data.min.x) + ", " + std::to_string(data.min.y) + ") - (" +
              std::to_string(data.max.x) + ", " + std::to_string(data.max.y) + ")");
    }
    if (static_cast<int64_t>(width) * height > (int64_t{1} << 28)) {
      throw_input_error(where, "dataWindow", "at most 2^28 pixels",
                        std::to_string(width) + " x " + std::to_string(height));
    }
    if ((expected_width >= 0 && width != expected_width) ||
        (expected_height >= 0 && height != expected_height)) {
      throw_input_error(where, "size",
                        std::to_string(expected_width) + " x " + std::to_string(expected_height),
                        std::to_string(width) + " x " + std::to_string(height));
    }
    const Imf::ChannelList& channels = header.channels();
    for (const ChannelSpec& spec : kChannels) {
      const Imf::Channel* channel = channels.findChannel(spec.name);
      if (!channel) {
        throw_input_error(where, std::string("channel \"") + spec.name + "\"",
                          std::string("a ") + type_name(spec.type) + " channel", "missing");
      }
      if (channel->type != spec.type) {
        throw_input_error(where, std::string("channel \"") + spec.name + "\"",
                          std::string("pixel type ") + type_name(spec.type),
                          type_name(channel->type));
      }
      if (channel->xSampling != 1 || channel->ySampling != 1) {
        throw_input_error(
            where, std::string("channel \"") + spec.name + "\"", "sampling 1 x 1",
            std::to_string(channel->xSampling) + " x " + std::to_string(channel->ySampling));
      }
    }
    if (!in.isComplete()) {
      throw_input_error(where, "", "a complete OpenEXR file", "missing scan lines (truncated?)");
    }
    labels.resize(width, height);
    std::array<char*, kChannels.size()> bases{};
    for (size_t i = 0; i < kChannels.size(); ++i) bases[i] = channel_data(labels, i);
    in.setFrameBuffer(frame_buffer(bases.data(), width));
    in.readPixels(data.min.y, data.max.y);
  } catch (const Error&) {
    throw;
  } catch (const std::exception& exception) {
    throw_input_error(where, "", "a readable OpenEXR label file", exception.what());
  }
  return labels;
}

}  // namespace rdpn
