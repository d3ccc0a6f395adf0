# The web player (web/) in headless Chromium. The tests skip with a message where Chromium cannot start.
# Not in the sanitizer build: the code under test is JavaScript and the CLI (which the CLI suites sanitize).
add_library(meshreel_headless_chromium STATIC headless_chromium.cpp)
target_link_libraries(meshreel_headless_chromium PUBLIC nlohmann_json::nlohmann_json)
target_include_directories(meshreel_headless_chromium PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

add_executable(meshreel_web_tests web_player_test.cpp)
target_link_libraries(meshreel_web_tests PRIVATE meshreel_core meshreel_opencv meshreel_headless_chromium GTest::gtest_main)
target_compile_definitions(meshreel_web_tests PRIVATE
  MESHREEL_CLI_EXE="$<TARGET_FILE:meshreel>"
  MESHREEL_SOURCE_DIR="${MESHREEL_SOURCE_DIR}")
add_dependencies(meshreel_web_tests meshreel)
# A few seconds each (one browser per test); the timeouts here and in the tests only bound a hung browser.
gtest_discover_tests(meshreel_web_tests PROPERTIES LABELS "web" TIMEOUT 900 DISCOVERY_TIMEOUT 300)
