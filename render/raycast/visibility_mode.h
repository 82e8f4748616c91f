#pragma once
// Which rule decides the visible part of an instance (mask_visib and the visible fields of
// scene_gt_info.json): bop_toolkit's bop19 test against a depth (visibility_row.h), the rule of
// BOP's own datasets, or the instance-id partition of the label pass. `rdpn-render scenes` always
// uses bop19 against its clean depth; the labels job (dataset/dataset_labels.h) takes either.
#include <string>

namespace rdpn {

enum class VisibilityMode {
  kBop19,      // bop19 against the depth PNG, or the rendered depth where there is none
  kPartition,  // the instance-id pass: the masks of an image partition its labelled pixels
};

/// "bop19", "partition"; throws rdpn::Error naming `where` for anything else.
VisibilityMode parse_visibility_mode(const std::string& text, const std::string& where);
const char* visibility_mode_name(VisibilityMode mode);

}  // namespace rdpn
