# Benchmarks: not part of scripts/test; run by scripts/bench. Each benchmark lives in its own .cmake file.
include(${CMAKE_CURRENT_SOURCE_DIR}/compression.cmake)
