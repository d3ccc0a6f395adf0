# The capture layer's suite. Its main() re-executes itself with MeshReel's private OpenNI2 driver folder, so
# the tests reach the virtual sensor through the real OpenNI2 (device, stream, recorder, .oni playback).
file(GLOB MESHREEL_CAPTURE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(meshreel_capture_tests ${MESHREEL_CAPTURE_TEST_SOURCES})
target_link_libraries(meshreel_capture_tests PRIVATE meshreel_capture meshreel_opencv GTest::gtest)
meshreel_path_definitions(meshreel_capture_tests
  MESHREEL_SHARED_DATA_DIR "${MESHREEL_SHARED_DATA_DIR}"
  MESHREEL_SOURCE_DIR "${MESHREEL_SOURCE_DIR}")
set(_labels capture)
if(MESHREEL_SANITIZE)
  set(_labels sanitize)
endif()
gtest_discover_tests(meshreel_capture_tests PROPERTIES LABELS "${_labels}" COST 10 TIMEOUT 600 DISCOVERY_TIMEOUT 300)  # first: see tests/cli
