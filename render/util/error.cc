#include "render/util/error.h"

#include <cstdio>
#include <exception>

namespace rdpn {

std::string input_error(const std::string& file, const std::string& field,
                        const std::string& expected, const std::string& found) {
  std::string message;
  auto append = [&message](const std::string& part) {
    if (part.empty()) return;
    if (!message.empty()) message += ": ";
    message += part;
  };
  append(file);
  append(field);
  std::string detail;
  if (!expected.empty()) detail = "expected " + expected;
  if (!found.empty()) detail += (detail.empty() ? "found " : ", found ") + found;
  append(detail);
  return message;
}

void throw_input_error(const std::string& file, const std::string& field,
                       const std::string& expected, const std::string& found) {
  throw Error(input_error(file, field, expected, found));
}

int report_current_exception(const char* program) {
  try {
    throw;
  } catch (const Error& error) {
    std::fprintf(stderr, "%s: error: %s\n", program, error.what());
    return kExitBadInput;
  } catch (const std::exception& error) {
    std::fprintf(stderr, "%s: internal error: %s\n", program, error.what());
  } catch (...) {
    std::fprintf(stderr, "%s: internal error: unknown exception\n", program);
  }
  return kExitInternal;
}

namespace detail {
void fail_check(const char* condition, const char* file, int line, const std::string& message) {
  std::ostringstream out;
  out << "internal check failed at " << file << ":" << line << ": " << condition;
  if (!message.empty()) out << " (" << message << ")";
  throw InternalError(out.str());
}
}  // namespace detail

}  // namespace rdpn
