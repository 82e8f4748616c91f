#pragma once
// The rdpn::Error that a callable throws, for tests of error messages.
#include <gtest/gtest.h>

#include <initializer_list>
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

/// Expects `call` to throw rdpn::Error whose message contains every one of `parts`.
template <typename F>
void expect_error(F&& call, std::initializer_list<std::string> parts) {
  try {
    call();
    ADD_FAILURE() << "no rdpn::Error thrown";
  } catch (const Error& error) {
    const std::string message = error.what();
    for (const std::string& part : parts) {
      EXPECT_NE(message.find(part), std::string::npos)
          << "message \"" << message << "\" lacks \"" << part << "\"";
    }
  }
}

}  // namespace rdpn::test
