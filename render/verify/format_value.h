#pragma once
// Internal to render/verify: how the table, the thresholds and the failure examples print a
// number (integers in full, others with 4 significant digits, "inf").
#include <string>

namespace rdpn {

std::string format_value(double value);

}  // namespace rdpn
