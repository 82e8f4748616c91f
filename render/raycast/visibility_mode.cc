#include "render/raycast/visibility_mode.h"

#include "render/util/error.h"

namespace rdpn {

VisibilityMode parse_visibility_mode(const std::string& text, const std::string& where) {
  if (text == "auto") return VisibilityMode::kAuto;
  if (text == "bop19") return VisibilityMode::kBop19;
  if (text == "partition") return VisibilityMode::kPartition;
  throw_input_error(where, "", "auto, bop19 or partition", "\"" + text + "\"");
}

const char* visibility_mode_name(VisibilityMode mode) {
  switch (mode) {
    case VisibilityMode::kAuto:
      return "auto";
    case VisibilityMode::kBop19:
      return "bop19";
    case VisibilityMode::kPartition:
      return "partition";
  }
  return "?";
}

}  // namespace rdpn
