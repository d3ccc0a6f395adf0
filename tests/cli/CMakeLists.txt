file(GLOB MESHREEL_CLI_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(MESHREEL_CLI_TEST_SOURCES)
  add_executable(meshreel_cli_tests ${MESHREEL_CLI_TEST_SOURCES})
  target_link_libraries(meshreel_cli_tests PRIVATE meshreel_core meshreel_opencv nlohmann_json::nlohmann_json GTest::gtest_main)
  meshreel_path_definitions(meshreel_cli_tests
    MESHREEL_CLI_EXE "$<TARGET_FILE:meshreel>"
    MESHREEL_SOURCE_DIR "${MESHREEL_SOURCE_DIR}"
    MESHREEL_SHARED_DATA_DIR "${MESHREEL_SHARED_DATA_DIR}")
  add_dependencies(meshreel_cli_tests meshreel)
  set(_labels cli)
  if(MESHREEL_SANITIZE)
    set(_labels sanitize)
    target_compile_definitions(meshreel_cli_tests PRIVATE MESHREEL_SANITIZED=1)
  endif()
  # COST: ctest starts costly tests first; a fresh clone has no timing history, and without it the CLI suite (the
  # longest tests: the demo runs the whole pipeline) would start last and stretch the run.
  gtest_discover_tests(meshreel_cli_tests PROPERTIES LABELS "${_labels}" COST 20 DISCOVERY_TIMEOUT 300)
endif()
