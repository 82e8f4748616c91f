#pragma once
// Running rdpn-render as a child process that the test kills (crash-consistency tests).
#include <chrono>
#include <string>
#include <vector>

namespace rdpn::test {

/// Starts rdpn-render with `arguments` (stdout and stderr to /dev/null) and sends it SIGKILL
/// after `delay` unless it has exited by then. Returns true when it was killed, false when it
/// had finished (its exit status is then in `exit_code`, if given).
bool run_render_killed_after(const std::vector<std::string>& arguments,
                             std::chrono::milliseconds delay, int* exit_code = nullptr);

}  // namespace rdpn::test
