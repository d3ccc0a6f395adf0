# Benchmarks (not part of scripts/test): configure with -DMESHREEL_BUILD_BENCH=ON.
add_executable(capture_bench capture_bench.cpp)
target_link_libraries(capture_bench PRIVATE meshreel_capture)
target_compile_definitions(capture_bench PRIVATE MESHREEL_SHARED_DATA_DIR="${MESHREEL_SOURCE_DIR}/../shared/data"
  MESHREEL_SOURCE_MESH="${MESHREEL_SOURCE_DIR}/data/ict-face/ict_neutral.obj")
