# Benchmarks: not part of the test suite (scripts/test never builds them); scripts/bench configures
# build-bench/ with -DMESHREEL_BUILD_BENCH=ON, runs them and writes their tables into docs/benchmarks.md.
# The option is declared here, so it is OFF unless given on the command line (the top-level CMakeLists
# only includes this folder when it is ON).
option(MESHREEL_BUILD_BENCH "Build the benchmarks in tests/bench" OFF)

if(NOT DEFINED MESHREEL_SHARED_DATA_DIR)
  set(MESHREEL_SHARED_DATA_DIR "${MESHREEL_SOURCE_DIR}/../shared/data" CACHE PATH "Folder with the shared real test data")
endif()

add_custom_target(meshreel_bench)

# kdtree: meshreel::KdTree (nanoflann) vs FLANN. FLANN is optional and only ever used here: the product
# does not depend on it (docs/dependencies.md).
add_executable(meshreel_kdtree_bench kdtree_bench.cpp)
target_link_libraries(meshreel_kdtree_bench PRIVATE meshreel_core)
target_compile_definitions(meshreel_kdtree_bench PRIVATE MESHREEL_SHARED_DATA_DIR="${MESHREEL_SHARED_DATA_DIR}")
pkg_check_modules(FLANN QUIET IMPORTED_TARGET flann)
if(FLANN_FOUND)
  message(STATUS "kdtree bench: FLANN ${FLANN_VERSION} found, FLANN columns on")
  target_compile_definitions(meshreel_kdtree_bench PRIVATE MESHREEL_HAVE_FLANN=1)
  # Imported, so its include directories are SYSTEM: FLANN's own warnings do not trip -Werror.
  target_link_libraries(meshreel_kdtree_bench PRIVATE PkgConfig::FLANN)
else()
  message(STATUS "kdtree bench: FLANN not found (pkg-config flann), FLANN columns skipped")
endif()
add_dependencies(meshreel_bench meshreel_kdtree_bench)

# compression: legacy .3ba vs v1 vs PC2 (+zstd) vs glTF morph targets, on ICT, Fox and MorphStressTest.
include(${CMAKE_CURRENT_SOURCE_DIR}/compression.cmake)
add_dependencies(meshreel_bench compression_bench)

# registration: bunny rigid accuracy and speed, non-rigid accuracy on virtual scans of ICT expressions.
add_executable(registration_bench registration_bench.cpp)
target_link_libraries(registration_bench PRIVATE meshreel_core)
target_compile_definitions(registration_bench PRIVATE MESHREEL_SOURCE_DIR="${MESHREEL_SOURCE_DIR}")
# (c) compares our ICP with Open3D 0.16's (Debian's libopen3d-dev, found by the top-level CMakeLists). Only
# open3d_icp.cpp includes Open3D, and only this benchmark links it; without it mode `open3d` says so.
if(Open3D_FOUND)
  find_package(OpenMP REQUIRED)  # omp_set_num_threads: Open3D's loops run on one thread, like ours
  target_sources(registration_bench PRIVATE open3d_icp.cpp)
  target_link_libraries(registration_bench PRIVATE Open3D::Open3D OpenMP::OpenMP_CXX)
  target_compile_definitions(registration_bench PRIVATE MESHREEL_HAVE_OPEN3D=1)
else()
  target_compile_definitions(registration_bench PRIVATE MESHREEL_HAVE_OPEN3D=0)
endif()
add_dependencies(meshreel_bench registration_bench)

# tracking: whole takes (a recorded performance, synthetic ones) tracked against ground truth.
add_executable(tracking_bench tracking_bench.cpp)
target_link_libraries(tracking_bench PRIVATE meshreel_core)
target_compile_definitions(tracking_bench PRIVATE MESHREEL_SOURCE_DIR="${MESHREEL_SOURCE_DIR}")
add_dependencies(meshreel_bench tracking_bench)

# capture: back-projection, combining frames, recording through OpenNI2 with the virtual sensor.
add_executable(capture_bench capture_bench.cpp)
target_link_libraries(capture_bench PRIVATE meshreel_capture)
target_compile_definitions(capture_bench PRIVATE MESHREEL_SHARED_DATA_DIR="${MESHREEL_SOURCE_DIR}/../shared/data"
  MESHREEL_SOURCE_MESH="${MESHREEL_SOURCE_DIR}/data/ict-face/ict_neutral.obj")
add_dependencies(meshreel_bench capture_bench)

# readers: every file reader timed at five doubling input sizes, the exponent of time against file size
# fitted (issue: no reader slower than linear in the file's size). The virtual sensor's spec and --intrinsics
# parsers live in capture_base (no OpenNI needed); OpenCV writes the TIFF inputs.
add_executable(reader_scaling_bench reader_scaling_bench.cpp)
target_link_libraries(reader_scaling_bench PRIVATE meshreel_core meshreel_capture_base meshreel_opencv)
add_dependencies(meshreel_bench reader_scaling_bench)

# repair: hole filling against CGAL's triangulate_refine_and_fair_hole, Poisson Open3D vs CGAL. CGAL is
# compiled only here (its headers take minutes), and only when found.
find_package(CGAL CONFIG QUIET)
add_executable(repair_bench repair_bench.cpp)
target_link_libraries(repair_bench PRIVATE meshreel_reconstruct)
target_include_directories(repair_bench PRIVATE ${MESHREEL_SOURCE_DIR}/tests/core/repair)
target_compile_definitions(repair_bench PRIVATE MESHREEL_SHARED_DATA_DIR="${MESHREEL_SOURCE_DIR}/../shared/data")
if(CGAL_FOUND)
  target_link_libraries(repair_bench PRIVATE CGAL::CGAL)
  target_compile_definitions(repair_bench PRIVATE MESHREEL_HAVE_CGAL=1)
else()
  message(STATUS "CGAL not found: repair_bench runs without the CGAL comparison")
endif()
add_dependencies(meshreel_bench repair_bench)

# web: the web player's decode time in headless Chromium beside the desktop decoder's (ICT sequence).
add_executable(web_player_bench web_player_bench.cpp ${MESHREEL_SOURCE_DIR}/tests/web/headless_chromium.cpp)
target_link_libraries(web_player_bench PRIVATE meshreel_core nlohmann_json::nlohmann_json)
target_include_directories(web_player_bench PRIVATE ${MESHREEL_SOURCE_DIR}/tests/web)
target_compile_definitions(web_player_bench PRIVATE MESHREEL_SOURCE_DIR="${MESHREEL_SOURCE_DIR}" MESHREEL_CLI_EXE="$<TARGET_FILE:meshreel>")
add_dependencies(web_player_bench meshreel)
add_dependencies(meshreel_bench web_player_bench)

# prepare: `meshreel prepare` on a 2M-triangle OBJ with an 8k texture, built from the scanned head and cached
# in the build folder (issue 12's "under a minute and under 4 GB, with progress"); its decimate step beside
# Open3D's quadric decimation when Open3D is found (only open3d_decimate.cpp includes it).
add_executable(prepare_bench prepare_bench.cpp)
target_link_libraries(prepare_bench PRIVATE meshreel_core meshreel_opencv nlohmann_json::nlohmann_json)
target_compile_definitions(prepare_bench PRIVATE MESHREEL_SOURCE_DIR="${MESHREEL_SOURCE_DIR}"
  MESHREEL_SHARED_DATA_DIR="${MESHREEL_SHARED_DATA_DIR}" MESHREEL_CLI_EXE="$<TARGET_FILE:meshreel>"
  MESHREEL_BENCH_WORK_DIR="${CMAKE_CURRENT_BINARY_DIR}/prepare_input")
if(Open3D_FOUND)
  find_package(OpenMP REQUIRED)
  target_sources(prepare_bench PRIVATE open3d_decimate.cpp)
  target_link_libraries(prepare_bench PRIVATE Open3D::Open3D OpenMP::OpenMP_CXX)
  target_compile_definitions(prepare_bench PRIVATE MESHREEL_HAVE_OPEN3D=1)
else()
  target_compile_definitions(prepare_bench PRIVATE MESHREEL_HAVE_OPEN3D=0)
endif()
add_dependencies(prepare_bench meshreel)
add_dependencies(meshreel_bench prepare_bench)
