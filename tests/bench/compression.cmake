# The compression benchmark (scripts/bench compression). Included from tests/bench/CMakeLists.txt.
add_executable(compression_bench ${CMAKE_CURRENT_LIST_DIR}/compression_bench.cpp)
target_link_libraries(compression_bench PRIVATE meshreel_core PkgConfig::ZSTD)
target_compile_definitions(compression_bench PRIVATE MESHREEL_SOURCE_DIR="${MESHREEL_SOURCE_DIR}")

# GPU playback against CPU playback (scripts/bench compression runs it under xvfb-run). Needs the render
# layer, so only with MESHREEL_BUILD_GUI.
if(TARGET meshreel_render)
  find_package(glfw3 3.3 REQUIRED)
  find_package(OpenGL REQUIRED)
  add_executable(playback_gpu_bench ${CMAKE_CURRENT_LIST_DIR}/playback_gpu_bench.cpp)
  target_link_libraries(playback_gpu_bench PRIVATE meshreel_render glfw OpenGL::GL)
  target_compile_definitions(playback_gpu_bench PRIVATE MESHREEL_SOURCE_DIR="${MESHREEL_SOURCE_DIR}")
endif()
