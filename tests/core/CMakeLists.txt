# One executable for the core suites keeps link time low; ctest sees each test case separately.
file(GLOB_RECURSE MESHREEL_CORE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(meshreel_core_tests ${MESHREEL_CORE_TEST_SOURCES})
target_link_libraries(meshreel_core_tests PRIVATE meshreel_core meshreel_opencv GTest::gtest_main)
target_include_directories(meshreel_core_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
meshreel_path_definitions(meshreel_core_tests
  MESHREEL_SHARED_DATA_DIR "${MESHREEL_SHARED_DATA_DIR}"
  MESHREEL_TEST_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../data")
# The sanitizer build labels its tests "sanitize" (a single label: gtest_discover_tests splits lists).
set(_labels core)
if(MESHREEL_SANITIZE)
  set(_labels sanitize)
  # Tests that replay long takes run shorter under the sanitizers (a frame costs 6-8x more there); the
  # Release run keeps the full length and the quality targets. On the test target only, so the libraries'
  # objects stay the same and ccache keeps them.
  target_compile_definitions(meshreel_core_tests PRIVATE MESHREEL_SANITIZED=1)
endif()
gtest_discover_tests(meshreel_core_tests PROPERTIES LABELS "${_labels}" DISCOVERY_TIMEOUT 300)
