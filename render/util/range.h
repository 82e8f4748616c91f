#pragma once
// Closed value ranges [min, max] that configuration files give as [min, max] or one number.
namespace rdpn {

struct Range {
  double min = 0, max = 0;
};

struct IntRange {
  int min = 0, max = 0;
};

}  // namespace rdpn
