// rdpn-render preview: a contact sheet of a split (RGB, depth, visible masks, region map per
// frame) to judge a recipe at a glance.
#include <cstdio>
#include <memory>

#include "render/cli/commands.h"
#include "render/util/error.h"
#include "render/verify/contact_sheet.h"

namespace rdpn::cli {

Command add_preview_command(CLI::App& app) {
  auto options = std::make_shared<ContactSheetOptions>();
  auto out = std::make_shared<std::filesystem::path>();
  CLI::App* command = app.add_subcommand(
      "preview", "Write a contact sheet of a split: RGB, depth, visible masks, region map");
  command->add_option("--dataset", options->dataset_dir, "Dataset folder (SPLIT/ inside)")
      ->required();
  command->add_option("--split", options->split, "Split name")->required();
  command->add_option("--out", *out, "Sheet image (.png or .jpg)")->required();
  command->add_option("--images", options->images, "Frames (rows), spread over the split")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  command->add_option("--width", options->tile_width, "Width of each tile, pixels")
      ->capture_default_str()
      ->check(CLI::Range(16, 4096));
  return [options, out]() {
    write_contact_sheet(*out, *options);
    std::printf("contact sheet: %s\n", out->c_str());
    return rdpn::kExitOk;
  };
}

}  // namespace rdpn::cli
