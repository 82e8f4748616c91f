# rdpn_render: the data-generation library. It must never link LibTorch.

# libdeflate (Debian: libdeflate-dev) inflates grayscale PNGs in png_gray.cc.
find_path(LIBDEFLATE_INCLUDE_DIR libdeflate.h)
find_library(LIBDEFLATE_LIBRARY deflate)
if(NOT LIBDEFLATE_INCLUDE_DIR OR NOT LIBDEFLATE_LIBRARY)
  message(FATAL_ERROR "libdeflate not found (libdeflate.h, libdeflate.so): install the Debian "
                      "package libdeflate-dev (scripts/setup.sh does)")
endif()

add_library(rdpn_render
  anchors.cc
  camera_sampler.cc
  contact_sheet.cc
  atomic_file.cc
  bop_io.cc
  camera.cc
  dataset_labels.cc
  dataset_writer.cc
  error.cc
  flying_dataset.cc
  gt_info.cc
  image_io.cc
  png_gray.cc
  json_io.cc
  label_file.cc
  label_renderer.cc
  materials.cc
  mesh_import.cc
  model_info.cc
  object_db.cc
  pbr_renderer.cc
  physics.cc
  placement.cc
  ply_writer.cc
  procedural_shapes.cc
  procedural_texture.cc
  ray_caster.cc
  recipe.cc
  recipe_dataset.cc
  run_deflate.cc
  scene_sampler.cc
  sensor_noise.cc
  shading.cc
  verify.cc
  verify_report.cc
  visibility_row.cc
)
# The bop19 row test vectorises only when sqrt need not set errno (its results are the same).
set_source_files_properties(visibility_row.cc PROPERTIES COMPILE_OPTIONS -fno-math-errno)
target_include_directories(rdpn_render PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(rdpn_render PRIVATE ${RDPN_WARNINGS})
target_link_libraries(rdpn_render
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json opencv_core opencv_imgproc opencv_imgcodecs
  PRIVATE embree assimp::assimp OpenEXR::OpenEXR TBB::tbb yaml-cpp ${BULLET_LIBRARIES}
          ${LIBDEFLATE_LIBRARY})
target_include_directories(rdpn_render SYSTEM PRIVATE ${BULLET_INCLUDE_DIRS}
                           ${LIBDEFLATE_INCLUDE_DIR})

add_executable(rdpn-render
  cli/labels_command.cc
  cli/main.cc
  cli/models_command.cc
  cli/preview_command.cc
  cli/scenes_command.cc
  cli/verify_command.cc
)
target_compile_options(rdpn-render PRIVATE ${RDPN_WARNINGS})
target_link_libraries(rdpn-render PRIVATE rdpn_render CLI11::CLI11 TBB::tbb)
