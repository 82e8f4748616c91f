#pragma once
// A contact sheet of a BOP split, to judge a recipe at a glance: one row per sampled frame with
// its RGB image, depth (turbo colour map, missing depth black), visible masks (one colour per
// instance over the dimmed image) and region map (one colour per object and anchor) side by side.
#include <filesystem>
#include <opencv2/core.hpp>
#include <string>

namespace rdpn {

struct ContactSheetOptions {
  std::filesystem::path dataset_dir;  // DATASET (SPLIT/ inside)
  std::string split;
  int images = 8;        // rows: frames spread evenly over the split, in (scene, im) order
  int tile_width = 320;  // pixels per tile; heights keep the aspect ratio
};

/// The sheet as a CV_8UC3 BGR image. Throws rdpn::Error naming the file for a missing split or
/// unreadable files; frames without labels/ get an empty region tile.
cv::Mat make_contact_sheet(const ContactSheetOptions& options);

/// make_contact_sheet written atomically to `file` (PNG, or JPG by extension).
void write_contact_sheet(const std::filesystem::path& file, const ContactSheetOptions& options);

}  // namespace rdpn
