# The compression benchmark (scripts/bench compression). Included from tests/bench/CMakeLists.txt.
add_executable(compression_bench ${CMAKE_CURRENT_LIST_DIR}/compression_bench.cpp)
target_link_libraries(compression_bench PRIVATE meshreel_core PkgConfig::ZSTD)
target_compile_definitions(compression_bench PRIVATE MESHREEL_SOURCE_DIR="${MESHREEL_SOURCE_DIR}")
