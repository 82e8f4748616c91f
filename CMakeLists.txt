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

add_subdirectory(render)
# train/ (the LibTorch trainer) joins the build when it has sources: see train/README.md.
if(RDPN_BUILD_TRAIN AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/train/CMakeLists.txt)
  add_subdirectory(train)
endif()

if(RDPN_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
