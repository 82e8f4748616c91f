#pragma once
// Which rule decides the visible part of an instance (mask_visib and the visible fields of
// scene_gt_info.json): bop_toolkit's bop19 test against measured depth (visibility_row.h) or the
// instance-id partition of the label pass. The labels job (dataset/dataset_labels.h) applies it.
#include <string>

namespace rdpn {

enum class VisibilityMode {
  kAuto,       // bop19 with measured depth, partition without (dataset/dataset_labels.h says when)
  kBop19,      // bop19 wherever the image has a depth PNG, partition where it has none
  kPartition,  // the instance-id pass, always
};

/// "auto", "bop19", "partition"; throws rdpn::Error naming `where` for anything else.
VisibilityMode parse_visibility_mode(const std::string& text, const std::string& where);
const char* visibility_mode_name(VisibilityMode mode);

}  // namespace rdpn
