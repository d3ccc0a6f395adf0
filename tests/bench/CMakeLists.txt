# Benchmarks: not part of the test suite (scripts/test); built with -DMESHREEL_BUILD_BENCH=ON.
add_executable(registration_bench registration_bench.cpp)
target_link_libraries(registration_bench PRIVATE meshreel_core)
target_compile_definitions(registration_bench PRIVATE MESHREEL_SOURCE_DIR="${MESHREEL_SOURCE_DIR}")
