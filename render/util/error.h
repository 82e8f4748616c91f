#pragma once
// The project's one error policy.
//
// - User, configuration, data and I/O errors throw rdpn::Error. The message names the file, the
//   key or field, what was expected and what was found. Build messages with input_error().
// - Internal invariants (programmer errors) use RDPN_CHECK, which throws rdpn::InternalError with
//   the source location; it is never used to validate input.
// - Both binaries catch both, print the message and exit with the codes below
//   (report_current_exception()): 0 ok, 1 a check failed (rdpn-render verify), 2 bad input,
//   3 internal error.
#include <sstream>
#include <stdexcept>
#include <string>

namespace rdpn {

/// An error in what the user gave us (files, options, data). Its message is shown as it is.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A broken internal invariant: a bug in this project, not in the input.
class InternalError : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

/// "FILE: FIELD: expected EXPECTED, found FOUND". Any part may be empty and is then left out.
std::string input_error(const std::string& file, const std::string& field,
                        const std::string& expected, const std::string& found);

/// Throws Error(input_error(...)).
[[noreturn]] void throw_input_error(const std::string& file, const std::string& field,
                                    const std::string& expected, const std::string& found);

/// The exit codes of rdpn-render and rdpn-train.
enum ExitCode : int { kExitOk = 0, kExitCheckFailed = 1, kExitBadInput = 2, kExitInternal = 3 };

/// Call inside a catch block: prints the exception in flight to stderr as "PROGRAM: error: ..."
/// (rdpn::Error: kExitBadInput) or "PROGRAM: internal error: ..." (anything else:
/// kExitInternal) and returns that code.
int report_current_exception(const char* program);

namespace detail {
[[noreturn]] void fail_check(const char* condition, const char* file, int line,
                             const std::string& message);
}  // namespace detail

}  // namespace rdpn

/// Checks an internal invariant; the optional stream expression adds context:
///   RDPN_CHECK(k > 0) << "k = " << k;
#define RDPN_CHECK(condition) \
  if (condition) {            \
  } else                      \
    ::rdpn::detail::CheckFailure(#condition, __FILE__, __LINE__).stream()

namespace rdpn::detail {
/// Collects the message of a failed RDPN_CHECK and throws InternalError when destroyed.
class CheckFailure {
 public:
  CheckFailure(const char* condition, const char* file, int line)
      : condition_(condition), file_(file), line_(line) {}
  CheckFailure(const CheckFailure&) = delete;
  CheckFailure& operator=(const CheckFailure&) = delete;
  ~CheckFailure() noexcept(false) { fail_check(condition_, file_, line_, stream_.str()); }
  std::ostream& stream() { return stream_; }

 private:
  const char* condition_;
  const char* file_;
  int line_;
  std::ostringstream stream_;
};
}  // namespace rdpn::detail
