// rdpn-render: synthetic RGB-D data with exact RDPN labels, in the BOP format.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <map>

#include "render/cli/commands.h"
#include "render/util/error.h"

int main(int argc, char** argv) {
  CLI::App app{"rdpn-render: exact RGB-D data and RDPN labels in the BOP format"};
  app.require_subcommand(1);
  std::map<std::string, rdpn::cli::Command> commands;
  commands["labels"] = rdpn::cli::add_labels_command(app);
  commands["models"] = rdpn::cli::add_models_command(app);
  commands["preview"] = rdpn::cli::add_preview_command(app);
  commands["scenes"] = rdpn::cli::add_scenes_command(app);
  commands["verify"] = rdpn::cli::add_verify_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& error) {
    return app.exit(error) == 0 ? rdpn::kExitOk : rdpn::kExitBadInput;  // --help is no error
  }
  try {
    for (const auto& [name, run] : commands) {
      if (app.got_subcommand(name)) return run();
    }
  } catch (...) {
    return rdpn::report_current_exception("rdpn-render");
  }
  return rdpn::kExitBadInput;
}
