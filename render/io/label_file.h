#pragma once
// The per-image label file labels/{im_id:06d}.exr (DESIGN.md section 3): one ZIP-compressed
// scanline OpenEXR image, width x height, channels (any OpenEXR tool reads them):
//
//   instance             UINT   visible instance: gt index + 1, 0 for none
//   depth                FLOAT  clean camera z of the first hit, mm (0 where nothing is hit)
//   obj.X obj.Y obj.Z    FLOAT  object coordinates of the visible surface point, mm (0 if none)
//   region               UINT   1 + index of the nearest anchor of that object, 0 for none
//   residual.X/.Y/.Z     FLOAT  obj - anchor[region - 1], object frame, mm (0 if none)
//
// Labels come from one ray through each pixel centre: never filtered or anti-aliased.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <vector>

namespace rdpn {

/// Per-pixel label maps of one image, row-major (index = v * width + u).
struct LabelImage {
  int width = 0, height = 0;
  std::vector<uint32_t> instance;  // gt index + 1, 0 = none
  std::vector<float> depth_mm;     // camera z of the first hit of anything, 0 = none
  std::vector<float> obj_x, obj_y, obj_z;
  std::vector<uint32_t> region;  // 1 + anchor index, 0 = none
  std::vector<float> res_x, res_y, res_z;

  void resize(int w, int h);  // zero-fills every map
  /// True when the image is w x h and every map holds w * h pixels.
  bool has_size(int w, int h) const;
  size_t pixel_count() const { return static_cast<size_t>(width) * height; }
};

/// Where the maps of a LabelImage may be non-zero: in row v, columns [begin[v], end[v]) (begin ==
/// end: nowhere); every map is 0 outside. Unknown (anywhere) while the vectors are empty.
struct LabelExtent {
  std::vector<int> begin, end;  // one entry per row when known

  bool known() const { return !begin.empty(); }
  void clear() {
    begin.clear();
    end.clear();
  }
};

/// Writes `labels` atomically as described above. A known `extent` must describe `labels` (it
/// lets the encoder skip the zeros outside it); the file does not depend on it.
void write_label_exr(const std::filesystem::path& file, const LabelImage& labels,
                     const LabelExtent& extent = {});

/// Reads a label file; throws rdpn::Error naming the file and the channel that is missing or of
/// the wrong type, for a missing, truncated or non-EXR file, and for a data window that is not
/// the display window starting at (0, 0).
LabelImage read_label_exr(const std::filesystem::path& file);
/// The same, and also throws unless the image is expected_width x expected_height.
LabelImage read_label_exr(const std::filesystem::path& file, int expected_width,
                          int expected_height);

}  // namespace rdpn
