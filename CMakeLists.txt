cmake_minimum_required(VERSION 3.20)
project(MeshReel VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(MESHREEL_BUILD_GUI "Build the render layer and meshreel-studio" ON)
option(MESHREEL_BUILD_TESTS "Build the GoogleTest suites" ON)
option(MESHREEL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(MESHREEL_WERROR "Treat warnings as errors" ON)
option(MESHREEL_FUZZ "Build the libFuzzer harnesses in tests/fuzz (clang; scripts/fuzz)" OFF)
option(MESHREEL_BUILD_BENCH "Build the benchmarks in tests/bench (not part of scripts/test)" OFF)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

# -Wno-restrict: GCC 12 at -O3 reports impossible memcpy overlaps inside std::string concatenation
# (GCC bug 105329); it is noise, not a finding.
add_compile_options(-Wall -Wextra -Wno-unused-parameter)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  add_compile_options(-Wno-restrict)  # GCC 12's false positives in std::string inlines (clang has no such flag)
endif()
if(MESHREEL_WERROR)
  add_compile_options(-Werror)
endif()
if(MESHREEL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

if(MESHREEL_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "MESHREEL_FUZZ needs clang++ (libFuzzer): scripts/fuzz sets CXX=clang++")
  endif()
  # Coverage for libFuzzer everywhere, AddressSanitizer and UBSan to turn silent memory errors into findings.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(TinyGLTF REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(Threads REQUIRED)
find_package(meshoptimizer REQUIRED)  # Debian's libmeshoptimizer-dev: the .3ba v1 topology codec
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)

# Debian ships no CMake config for the split OpenCV -dev packages: only core, imgproc, imgcodecs and video (the
# texture term's dense optical flow) are used.
find_path(OPENCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
foreach(_m core imgproc imgcodecs video)
  find_library(OPENCV_${_m}_LIB opencv_${_m} REQUIRED)
endforeach()
add_library(meshreel_opencv INTERFACE)
target_include_directories(meshreel_opencv SYSTEM INTERFACE ${OPENCV_INCLUDE_DIR})
target_link_libraries(meshreel_opencv INTERFACE ${OPENCV_core_LIB} ${OPENCV_imgproc_LIB} ${OPENCV_imgcodecs_LIB} ${OPENCV_video_LIB})

set(MESHREEL_SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR})
include(${CMAKE_CURRENT_SOURCE_DIR}/cmake/MeshreelPaths.cmake)

# Optional: the screened Poisson backend (meshreel_reconstruct) and the CGAL comparison (bench only).
find_package(Open3D CONFIG QUIET)
if(NOT Open3D_FOUND)
  message(STATUS "Open3D not found: meshreel repair --poisson-depth will report that it is unavailable")
endif()

add_subdirectory(src/core)
add_subdirectory(src/capture)
add_subdirectory(src/reconstruct)
if(MESHREEL_BUILD_GUI)
  add_subdirectory(src/render)
  add_subdirectory(src/app)
endif()
add_subdirectory(src/cli)

if(MESHREEL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(MESHREEL_FUZZ AND NOT MESHREEL_BUILD_TESTS)
  add_subdirectory(tests/fuzz)
endif()
if(MESHREEL_BUILD_BENCH)
  add_subdirectory(tests/bench)
endif()
