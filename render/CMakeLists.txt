# rdpn_render: the data-generation library, one static library per folder (layers, bottom up;
# each may include only the folders it DEPENDS on, directly or through them). It must never link
# LibTorch. rdpn_render itself is the union, for the binaries, the trainer and the tests.

# libdeflate (Debian: libdeflate-dev) inflates grayscale PNGs in io/codec/png_gray.cc and
# deflates the label EXR's coded planes in io/codec/lz_deflate.cc.
find_path(LIBDEFLATE_INCLUDE_DIR libdeflate.h)
find_library(LIBDEFLATE_LIBRARY deflate)
if(NOT LIBDEFLATE_INCLUDE_DIR OR NOT LIBDEFLATE_LIBRARY)
  message(FATAL_ERROR "libdeflate not found (libdeflate.h, libdeflate.so): install the Debian "
                      "package libdeflate-dev (scripts/setup.sh does)")
endif()

# util: errors, randomness and seeds, progress, atomic files, JSON and YAML reading, little-endian
# integers.
rdpn_layer(render/util rdpn_render_util
  SOURCES util/atomic_file.cc util/error.cc util/file_lock.cc util/json_io.cc util/parallel_jobs.cc
          util/yaml_reader.cc
  LINK Eigen3::Eigen nlohmann_json::nlohmann_json yaml-cpp
  PRIVATE_LINK TBB::tbb)

# io/codec: byte-level encoders and decoders (deflate of runs, LZ deflate, grayscale PNG).
rdpn_layer(render/io/codec rdpn_render_codec
  SOURCES io/codec/lz_deflate.cc io/codec/png_deflate.cc io/codec/png_gray.cc io/codec/run_deflate.cc
  DEPENDS render/util
  PRIVATE_LINK ${LIBDEFLATE_LIBRARY})
target_include_directories(rdpn_render_codec SYSTEM PRIVATE ${LIBDEFLATE_INCLUDE_DIR})

# geometry: cameras, poses, meshes, anchors (mm, OpenCV camera frame).
rdpn_layer(render/geometry rdpn_render_geometry
  SOURCES geometry/anchors.cc geometry/camera.cc geometry/look_at.cc geometry/pixel_convention.cc
  DEPENDS render/util)

# io: BOP files, images, label files.
rdpn_layer(render/io rdpn_render_io
  SOURCES io/bop_io.cc io/exr_header_check.cc io/image_io.cc io/label_file.cc
  DEPENDS render/geometry render/io/codec
  LINK opencv_core opencv_imgproc opencv_imgcodecs
  PRIVATE_LINK OpenEXR::OpenEXR TBB::tbb)

# models: mesh import (PLY reader, assimp), the object database, models_info.json, PLY output,
# the model builder of `rdpn-render models`.
rdpn_layer(render/models rdpn_render_models
  SOURCES models/glb_header_check.cc models/mesh_import.cc models/model_builder.cc models/model_info.cc models/model_symmetries.cc models/object_db.cc
          models/ply_reader.cc models/ply_writer.cc
  DEPENDS render/io
  PRIVATE_LINK assimp::assimp TBB::tbb)

# raycast: Embree, the exact label pass, scene_gt_info, visibility rules.
rdpn_layer(render/raycast rdpn_render_raycast
  SOURCES raycast/gt_info.cc raycast/label_renderer.cc raycast/ray_caster.cc
          raycast/visibility_mode.cc raycast/visibility_row.cc raycast/visible_box.cc
  DEPENDS render/models
  PRIVATE_LINK embree TBB::tbb)
# The bop19 row test vectorises only when sqrt need not set errno (its results are the same).
set_source_files_properties(raycast/visibility_row.cc PROPERTIES COMPILE_OPTIONS -fno-math-errno)
# Version 4 label files store the object coordinates against a prediction in double arithmetic
# that every reader must reproduce bit for bit (label_file.h): no fused multiply-adds.
set_source_files_properties(io/label_file.cc PROPERTIES COMPILE_OPTIONS -ffp-contract=off)

# appearance: the PBR-like integrator, materials, textures, shading, sensor noise.
rdpn_layer(render/appearance rdpn_render_appearance
  SOURCES appearance/display_byte.cc appearance/materials.cc appearance/pbr_brdf.cc appearance/pbr_lights.cc
          appearance/pbr_renderer.cc appearance/pbr_sampling.cc appearance/pbr_surface.cc
          appearance/procedural_texture.cc appearance/sensor_noise.cc appearance/shading.cc
          appearance/tone_mapping.cc
  DEPENDS render/raycast
  PRIVATE_LINK TBB::tbb)

# scene: recipes, placement, physics, procedural shapes, cameras.
rdpn_layer(render/scene rdpn_render_scene
  SOURCES scene/camera_presets.cc scene/camera_sampler.cc scene/physics.cc scene/placement.cc
          scene/procedural_shapes.cc scene/recipe_reader.cc scene/builtin_recipes.cc
  DEPENDS render/appearance
  PRIVATE_LINK ${BULLET_LIBRARIES})
target_include_directories(rdpn_render_scene SYSTEM PRIVATE ${BULLET_INCLUDE_DIRS})

# dataset: the one dataset pipeline (recipes, the built-in flying one too), the labels job, the
# writer.
rdpn_layer(render/dataset rdpn_render_dataset
  SOURCES dataset/dataset_labels.cc dataset/dataset_writer.cc dataset/measured_depth.cc
          dataset/recipe_dataset.cc dataset/visibility_masks.cc
  DEPENDS render/scene
  PRIVATE_LINK TBB::tbb)

# verify: label checks, the verifier, its table and report, the contact sheet (the
# visibility rules are the dataset layer's).
rdpn_layer(render/verify rdpn_render_verify
  SOURCES verify/contact_sheet.cc verify/label_checks.cc verify/palette.cc verify/verify.cc
          verify/verify_report.cc verify/verify_result.cc verify/verify_table.cc
  DEPENDS render/dataset
  PRIVATE_LINK TBB::tbb)

# The whole renderer library.
add_library(rdpn_render INTERFACE)
target_link_libraries(rdpn_render INTERFACE rdpn_render_dataset rdpn_render_verify)

# cli: the rdpn-render subcommands.
set(RDPN_RENDER_CLI_SOURCES
  cli/labels_command.cc
  cli/main.cc
  cli/models_command.cc
  cli/preview_command.cc
  cli/scenes_command.cc
  cli/verify_command.cc
)
rdpn_layer(render/cli rdpn_render_cli
  CHECK ${RDPN_RENDER_CLI_SOURCES}
  DEPENDS render/dataset render/verify)
add_executable(rdpn-render ${RDPN_RENDER_CLI_SOURCES})
target_compile_options(rdpn-render PRIVATE ${RDPN_WARNINGS})
target_link_libraries(rdpn-render PRIVATE rdpn_render_cli CLI11::CLI11 TBB::tbb)
