#pragma once
// Running a command line through the shell from a test (the CLI tests of both halves).
#include <string>

namespace rdpn::test {

struct ShellOutcome {
  int exit_code = -1;  // the command's exit status; -1 when it did not exit (a signal)
  std::string output;  // stdout and stderr together
};

/// Runs `command` with /bin/sh, stderr merged into stdout, and waits for it.
ShellOutcome run_shell(const std::string& command);

}  // namespace rdpn::test
