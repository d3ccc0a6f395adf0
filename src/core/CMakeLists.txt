# meshreel_core: geometry, I/O, registration, compression. Eigen and small libraries only: never GL, GLFW,
# ImGui or OpenNI (docs/architecture.md).
# Debian's libdraco-dev ships a CMake config (draco::draco, the shared library): KHR_draco_mesh_compression.
find_package(draco CONFIG REQUIRED)

file(GLOB_RECURSE MESHREEL_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(meshreel_core STATIC ${MESHREEL_CORE_SOURCES})
target_include_directories(meshreel_core PUBLIC ${MESHREEL_SOURCE_DIR}/include)
target_include_directories(meshreel_core PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(meshreel_core
  PUBLIC Eigen3::Eigen Threads::Threads nlohmann_json::nlohmann_json  # io/project.h holds JSON values
  PRIVATE TinyGLTF::TinyGLTF PkgConfig::ZSTD meshreel_opencv
          meshoptimizer::meshoptimizer draco::draco)
set_property(TARGET meshreel_core PROPERTY POSITION_INDEPENDENT_CODE ON)  # linked into the virtual OpenNI2 driver
# Back-projection's row loop vectorises only when sqrt need not set errno; nothing there reads errno.
set_source_files_properties(camera/depth_frame.cpp PROPERTIES COMPILE_OPTIONS -fno-math-errno)
