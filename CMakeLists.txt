cmake_minimum_required(VERSION 3.18)
project(rdpn LANGUAGES CXX)

# One project, two halves: render/ (data generation, no LibTorch) and train/ (the RDPN trainer).
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(RDPN_BUILD_TESTS "Build the GoogleTest suites" ON)
option(RDPN_BUILD_TRAIN "Build the LibTorch trainer (train/); OFF builds the renderer alone" ON)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

set(RDPN_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wno-deprecated-declarations)

find_package(embree 3 REQUIRED)
find_package(assimp REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(OpenEXR REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(nlohmann_json REQUIRED)
find_package(TBB REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Bullet REQUIRED)  # BULLET_INCLUDE_DIRS, BULLET_LIBRARIES (Debian's BulletConfig.cmake)

# rdpn_layer(<folder> <target> [SOURCES ...] [CHECK ...] [DEPENDS <folder> ...] [LINK ...]
#            [PRIVATE_LINK ...])
# One library per folder: <target> builds <folder>'s sources and links the libraries of the
# folders it DEPENDS on (PUBLIC); CHECK names
# further files of the folder (an executable's sources) held to the same rule. Every source and header of the folder may include only its own
# folder's headers and those of the folders it depends on, directly or through them: a build
# step (scripts/check_layers.cmake) fails otherwise, so the layers stay what the tree shows.
function(rdpn_layer folder target)
  cmake_parse_arguments(L "" "" "SOURCES;CHECK;DEPENDS;LINK;PRIVATE_LINK" ${ARGN})
  set(allowed "")
  foreach(dep IN LISTS L_DEPENDS)
    get_property(dep_target GLOBAL PROPERTY RDPN_LAYER_TARGET_${dep})
    get_property(dep_allowed GLOBAL PROPERTY RDPN_LAYER_ALLOWED_${dep})
    if(NOT dep_target)
      message(FATAL_ERROR "rdpn_layer(${folder}): layer ${dep} is not defined (yet)")
    endif()
    list(APPEND allowed ${dep} ${dep_allowed})
    list(APPEND L_LINK ${dep_target})
  endforeach()
  list(REMOVE_DUPLICATES allowed)
  set_property(GLOBAL PROPERTY RDPN_LAYER_TARGET_${folder} ${target})
  set_property(GLOBAL PROPERTY RDPN_LAYER_ALLOWED_${folder} "${allowed}")

  # The folder's headers are checked too (header-only concepts included).
  string(REGEX REPLACE "^(render|train)/?" "" subdir "${folder}")
  file(GLOB files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${subdir}/*.h)
  foreach(f IN LISTS L_SOURCES L_CHECK)
    list(APPEND files ${CMAKE_CURRENT_SOURCE_DIR}/${f})
  endforeach()
  string(REPLACE "/" "_" stamp_name "${folder}")
  set(stamp ${CMAKE_CURRENT_BINARY_DIR}/layer_${stamp_name}.ok)
  add_custom_command(
    OUTPUT ${stamp}
    COMMAND ${CMAKE_COMMAND} "-DLAYER=${folder}" "-DALLOWED=${allowed}" "-DSOURCES=${files}"
            "-DSTAMP=${stamp}" -P ${PROJECT_SOURCE_DIR}/scripts/check_layers.cmake
    DEPENDS ${files} ${PROJECT_SOURCE_DIR}/scripts/check_layers.cmake
    COMMENT "Checking the includes of layer ${folder}" VERBATIM)
  add_custom_target(${target}_layer_check DEPENDS ${stamp})

  if(L_SOURCES)
    add_library(${target} STATIC ${L_SOURCES})
    target_include_directories(${target} PUBLIC ${PROJECT_SOURCE_DIR})
    target_compile_options(${target} PRIVATE ${RDPN_WARNINGS})
    target_link_libraries(${target} PUBLIC ${L_LINK} PRIVATE ${L_PRIVATE_LINK})
  else()
    add_library(${target} INTERFACE)
    target_include_directories(${target} INTERFACE ${PROJECT_SOURCE_DIR})
    target_link_libraries(${target} INTERFACE ${L_LINK})
  endif()
  add_dependencies(${target} ${target}_layer_check)
endfunction()


add_subdirectory(render)
# train/ (the LibTorch trainer) joins the build unless RDPN_BUILD_TRAIN is OFF.
if(RDPN_BUILD_TRAIN AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/train/CMakeLists.txt)
  add_subdirectory(train)
endif()

if(RDPN_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

# ---- RDPN_BUILD_FUZZERS (tests/fuzz/; scripts/fuzz.sh) -------------------------------------------
# libFuzzer targets of every reader of user files, built with clang in their own folder
# (build-fuzz/): the render/ and train/ libraries instrumented, ASan + UBSan.
option(RDPN_BUILD_FUZZERS "Build the libFuzzer targets of tests/fuzz (clang only)" OFF)
if(RDPN_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()
# ---- end RDPN_BUILD_FUZZERS ----------------------------------------------------------------------
