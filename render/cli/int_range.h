#pragma once
// "A:B" or "A" options of the subcommands (--scenes, --objects), parsed in one place.
#include <cstdio>
#include <string>
#include <utility>

#include "render/util/error.h"

namespace rdpn::cli {

/// Parses "A:B" (inclusive) or "A" (= "A:A"); throws rdpn::Error naming `option` with `expected`
/// when the text is neither, or when not 0 <= A <= B.
inline std::pair<int, int> parse_int_range(const std::string& text, const std::string& option,
                                           const std::string& expected) {
  int first = 0, last = 0;
  char tail = 0;
  if (std::sscanf(text.c_str(), "%d:%d%c", &first, &last, &tail) == 2) {
  } else if (std::sscanf(text.c_str(), "%d%c", &first, &tail) == 1) {
    last = first;
  } else {
    throw_input_error(option, "", expected, text);
  }
  if (first < 0 || last < first) throw_input_error(option, "", "0 <= FIRST <= LAST", text);
  return {first, last};
}

}  // namespace rdpn::cli
