#pragma once
// The subcommands of rdpn-render. Each registers its options on the app and returns the
// callback that runs it; the callback returns the process exit code.
#include <CLI/CLI.hpp>
#include <functional>

namespace rdpn::cli {

using Command = std::function<int()>;

Command add_labels_command(CLI::App& app);
Command add_models_command(CLI::App& app);
Command add_preview_command(CLI::App& app);
Command add_scenes_command(CLI::App& app);
Command add_verify_command(CLI::App& app);

}  // namespace rdpn::cli
