#pragma once
// A check of an OpenEXR file's header against the file's length, before OpenEXR reads it:
// OpenEXR 3.1 allocates and zero-fills an attribute of whatever size the header claims (up to
// 2 GB) before it finds the file too short, so a 200-byte hostile file would cost that memory
// and seconds of work (tests/fuzz/README.md); and it allocates line buffers for the data window
// a header claims, as the label reader does its maps.
#include <filesystem>

namespace rdpn {

/// Throws rdpn::Error naming `file` and the attribute when an attribute of a header claims a
/// negative size or more bytes than the file holds after it, and naming dataWindow when a
/// header's pixels (its data window times its channels' bytes per pixel) are more than 1032
/// times the file's length (the most that deflate, hence ZIP, ZIPS or RLE, expands; other
/// compressions are not checked): OpenEXR and the label reader would allocate them first.
/// Anything else it cannot parse (not an OpenEXR file, a name without its terminator) is left to
/// OpenEXR to report.
void check_exr_attribute_sizes(const std::filesystem::path& file);

}  // namespace rdpn
