# rdpn_render: the data-generation library. It must never link LibTorch.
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
)
target_include_directories(rdpn_render PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(rdpn_render PRIVATE ${RDPN_WARNINGS})
target_link_libraries(rdpn_render
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json opencv_core opencv_imgproc opencv_imgcodecs
  PRIVATE embree assimp::assimp OpenEXR::OpenEXR TBB::tbb yaml-cpp ${BULLET_LIBRARIES})
target_include_directories(rdpn_render SYSTEM PRIVATE ${BULLET_INCLUDE_DIRS})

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
