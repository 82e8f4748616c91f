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
/// Throws too where OpenEXR 3.1 would read an attribute to another length than its declared size
/// (a fixed-size type declared at another size, a channel list or string vector that does not end
/// at its size, a preview whose pixels do not fill it, a name longer than the version allows) and
/// so read every later attribute out of step with this walk, its size taken from other bytes.
/// Anything else it cannot parse (not an OpenEXR file, a file that ends inside its header) is
/// left to OpenEXR to report.
void check_exr_attribute_sizes(const std::filesystem::path& file);

}  // namespace rdpn
