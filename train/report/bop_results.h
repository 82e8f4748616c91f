#pragma once
// BOP results CSV (bop_toolkit's bop19 format, read by bop_toolkit's inout.load_bop_results):
//
//   scene_id,im_id,obj_id,score,R,t,time
//   1,3,5,0.87,r11 r12 r13 r21 r22 r23 r31 r32 r33,tx ty tz,0.042
//
// R is the row-major 3x3 rotation of cam_from_obj, t its translation in mm, time the seconds
// spent on the whole image (-1 if unknown). bop_toolkit requires the same time for every estimate
// of one image; write_bop_results enforces it.
#include <filesystem>
#include <string>
#include <vector>

#include "render/geometry/pose.h"

namespace rdpn::report {

struct PoseEstimate {
  int scene_id = 0, im_id = 0, obj_id = 0;
  double score = 1;
  Pose cam_from_obj;   // X_cam = R X_obj + t, mm
  double time_s = -1;  // per image, seconds; -1 = unknown
};

/// The header line, without the newline.
inline constexpr const char* kBopResultsHeader = "scene_id,im_id,obj_id,score,R,t,time";

/// The file's text: the header, then one line per estimate in the given order, numbers in their
/// shortest round-trip form (read_bop_results gives back the same doubles). Throws rdpn::Error
/// naming `where` and the estimate index for a non-finite number or a negative id, and naming
/// (scene_id, im_id) when the estimates of one image have different times.
std::string format_bop_results(const std::vector<PoseEstimate>& estimates,
                               const std::string& where = "BOP results");

/// Writes format_bop_results(estimates) to `file` atomically (errors name `file`).
void write_bop_results(const std::filesystem::path& file,
                       const std::vector<PoseEstimate>& estimates);

/// Reads a results CSV in file order. Line 1 is skipped when it is the header (as bop_toolkit
/// does); blank lines and a trailing '\r' are ignored. Throws rdpn::Error naming the file, the
/// line ("line 3") and the field (scene_id, im_id, obj_id, score, R, t or time) for anything
/// malformed, and naming the file when it is missing or unreadable. Times are not checked for
/// consistency.
std::vector<PoseEstimate> read_bop_results(const std::filesystem::path& file);

}  // namespace rdpn::report
