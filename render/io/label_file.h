#pragma once
// The per-image label file labels/{im_id:06d}.exr (DESIGN.md section 3): one ZIP-compressed
// scanline OpenEXR image, width x height, in one of four versions (README "The label file"):
//
// Version 1 (plain; no version attribute): every map as its own channel.
//   instance             UINT   visible instance: gt index + 1, 0 for none
//   depth                FLOAT  clean camera z of the first hit, mm (0 where nothing is hit)
//   obj.X obj.Y obj.Z    FLOAT  object coordinates of the visible surface point, mm (0 if none)
//   region               UINT   1 + index of the nearest anchor of that object, 0 for none
//   residual.X/.Y/.Z     FLOAT  obj - anchor[region - 1], object frame, mm (0 if none)
//
// Version 2 (compact; int attribute rdpnLabelVersion = 2): what cannot be derived, the floats
// coded so that ZIP compresses them.
//   instance, region     UINT   as in version 1
//   M.dhi, M.dlo         HALF   for M in depth, obj.X, obj.Y, obj.Z: the high and low 16 bits of
//                               d[u] = bits(M[u]) - bits(M[u - 1]) mod 2^32 along each row, with
//                               bits(M[-1]) = 0 (bits: the float's IEEE-754 pattern); read as
//                               uint16, M's bits are the running sum of d along the row
//   The residual maps are not stored: obj - anchor[region - 1] in float, with the anchors of the
//   instance's object, is what version 1 stores, bit for bit.
//
// Version 3 (int attribute rdpnLabelVersion = 3): version 2's channels and coding, with the depth
// map kept only inside the union of the instances' amodal silhouettes (mask/ of the same frame
// under the OpenCV pixel convention) and 0 outside: where no annotated object projects, the
// depth of the floor and the walls (about 40 % of a version-2 file of an lmo_pbr frame) is not
// stored. Every labelled pixel, and every pixel where an object is hidden by other geometry
// (what `verify` reads to tell occluders), keeps version 1's depth bit for bit.
//
// Version 4 (int attribute rdpnLabelVersion = 4; what `scenes` and `labels` write): version 3's
// channels and depth region, each coded value z-coded (zigzag: zz(d) = (d << 1) ^ (d >> 31), d
// as int32, so that small negative numbers keep their high bits 0), and the object coordinates
// predicted from the stored depth with the camera and the instance's pose, which the header
// carries (m33d rdpnCameraK: K row-major as BOP's cam_K; m44d rdpnPose.<instance>: [R t; 0 0 0 1]
// row-major, cam_from_obj, mm):
//   depth.dhi/.dlo    zz(bits(depth[u]) - bits(depth[u - 1])) along each row, as version 3
//   obj.A.dhi/.dlo    zz(bits(obj.A) - bits(predicted obj.A)), 0 where instance is 0, where the
//                     prediction (predict_object_coordinates below; double arithmetic, in this
//                     order, rounded to float) is R^T (p - t) of p = ((u - cx) / fx * z,
//                     (v - cy) / fy * z, z), z the stored depth: what the label pass computed up to
//                     its rounding, so that about 7 bits per coordinate remain where version 3
//                     stores about 15.
//
// Labels come from one ray through each pixel centre: never filtered or anti-aliased.
#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "render/geometry/anchors.h"
#include "render/geometry/camera.h"
#include "render/geometry/pose.h"
#include "render/io/bop_io.h"

namespace rdpn {

/// Per-pixel label maps of one image, row-major (index = v * width + u).
struct LabelImage {
  int width = 0, height = 0;
  std::vector<uint32_t> instance;  // gt index + 1, 0 = none
  std::vector<float> depth_mm;     // camera z of the first hit of anything, 0 = none
  std::vector<float> obj_x, obj_y, obj_z;
  std::vector<uint32_t> region;  // 1 + anchor index, 0 = none
  std::vector<float> res_x, res_y, res_z;

  /// Zero-fills every map; without `residuals` the residual maps are left empty.
  void resize(int w, int h, bool residuals = true);
  /// True when the image is w x h and every map holds w * h pixels; the residual maps may be
  /// empty instead (a version-2 file read without anchors).
  bool has_size(int w, int h) const;
  /// True when the residual maps are there (false for a version-2 file read without anchors).
  bool has_residuals() const { return res_x.size() == pixel_count(); }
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

/// The versions of the label file (above).
enum class LabelFormat {
  kPlain = 1,
  kCompact = 2,
  kCompactSilhouetteDepth = 3,
  kPredicted = 4,
};
/// What `scenes` and `labels` write unless told otherwise.
inline constexpr LabelFormat kDefaultLabelFormat = LabelFormat::kPredicted;
/// True for the versions that keep the depth only inside the silhouettes (3 and 4).
bool stores_silhouette_depth(LabelFormat format);
/// 1, 2, 3 or 4 -> the format; throws rdpn::Error naming `where` for anything else.
LabelFormat parse_label_format(int version, const std::string& where);

/// How hard the writer compresses a version-2 or -3 file (the file decodes the same either way):
/// kFast, a runs-only deflate (the default of `scenes` and `labels`, which write the same bytes
/// for the same frame), or kSmall, libdeflate's LZ77 (`render.label_compression: small`,
/// `labels --label-compression small`: about a fifth smaller on frames with floors and walls, at
/// 2.5 times the encoding time). Version 1 is always written with the runs-only deflate.
enum class LabelCompression { kFast, kSmall };
/// "fast" or "small" -> the encoder; throws rdpn::Error naming `where` for anything else.
LabelCompression parse_label_compression(const std::string& text, const std::string& where);
/// The encoder's name: "fast" or "small".
const char* to_string(LabelCompression compression);

/// What version 4 predicts the object coordinates from, besides the stored depth: the frame's
/// camera (pixel centres at integer (u, v), DESIGN.md) and the pose of instance i (gt index + 1)
/// at cam_from_obj[i - 1]. Written into the file's header.
struct LabelGeometry {
  Intrinsics camera;
  std::vector<Pose> cam_from_obj;
};

/// The geometry of an image of scene_gt.json / scene_camera.json: its camera and the poses of
/// its instances in gt order.
LabelGeometry label_geometry(const Intrinsics& camera, const std::vector<GtInstance>& instances);

/// Version 4's prediction of the object coordinates (x, y, z, mm) seen at pixel (u, v) at depth
/// z_mm: R^T (p - t) with p = ((u - cx) / fx * z, (v - cy) / fy * z, z), each coordinate
/// (R(0, k) q.x + R(1, k) q.y) + R(2, k) q.z in double, rounded to float. Writer and reader (and
/// any other decoder) must compute exactly this; label_file.cc is built without FMA contraction.
std::array<float, 3> predict_object_coordinates(int u, int v, float z_mm, const Intrinsics& camera,
                                                const Pose& cam_from_obj);

/// The anchors of the object that instance `instance` (gt index + 1) shows; null when there is
/// no such instance.
using InstanceAnchors = std::function<const AnchorSet*(uint32_t instance)>;

/// Writes `labels` atomically as described above. A known `extent` must describe `labels` (it
/// lets the encoder skip the zeros outside it); the file does not depend on it. The compact
/// versions ignore the residual maps (they may be empty). Version 3 needs `depth_region`: one
/// byte per pixel, row-major, non-zero inside the union of the instances' silhouettes (where
/// the depth map is stored), and so does version 4, which also needs `geometry` with a pose for
/// every instance of `labels`; the other versions ignore them.
void write_label_exr(const std::filesystem::path& file, const LabelImage& labels,
                     const LabelExtent& extent = {}, LabelFormat format = LabelFormat::kPlain,
                     LabelCompression compression = LabelCompression::kFast,
                     const std::vector<uint8_t>& depth_region = {},
                     const LabelGeometry& geometry = {});

/// Reads a label file of any version; throws rdpn::Error naming the file and the channel that
/// is missing or of the wrong type, for a missing, truncated or non-EXR file, for an unknown
/// version, for a data window that is not the display window starting at (0, 0), and for a
/// version-4 file whose header lacks the camera or the pose of an instance it shows. A
/// compact file's residual maps are derived with `anchors` (NaN at pixels whose instance has
/// no anchors or whose region is not one of them: `verify` reports those), or left empty
/// without them.
LabelImage read_label_exr(const std::filesystem::path& file, const InstanceAnchors& anchors = {});
/// The same, and also throws unless the image is expected_width x expected_height.
LabelImage read_label_exr(const std::filesystem::path& file, int expected_width,
                          int expected_height, const InstanceAnchors& anchors = {});
/// The version of a label file (its header only); throws as read_label_exr does.
LabelFormat label_file_format(const std::filesystem::path& file);

}  // namespace rdpn
