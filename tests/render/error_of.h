#pragma once
// The message of the rdpn::Error that a callable throws, for tests of error messages.
#include <gtest/gtest.h>

#include <string>

#include "render/util/error.h"

namespace rdpn::test {

/// The message of the rdpn::Error that `f` throws; a test failure and "" if it throws none.
template <typename F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const Error& error) {
    return error.what();
  }
  ADD_FAILURE() << "expected rdpn::Error";
  return "";
}

}  // namespace rdpn::test
