# meshreel_app_tests: the workbench model (Workspace, Jobs, commands, options) and the camera math; no
# display needed. meshreel_gui_tests: runs the real meshreel-studio under a display (scripts/test wraps
# ctest in xvfb-run) and inspects its screenshots.
find_path(STB_INCLUDE_DIR stb_image.h PATH_SUFFIXES stb REQUIRED)
find_library(STB_LIBRARY stb REQUIRED)

add_executable(meshreel_app_tests camera_test.cpp commands_test.cpp crop_gizmo_test.cpp gpu_animation_test.cpp jobs_test.cpp
  options_test.cpp project_session_test.cpp workspace_test.cpp)
target_link_libraries(meshreel_app_tests PRIVATE meshreel_app_model meshreel_render GTest::gtest_main)
# synthetic.h: the registration tests' shapes (the bent strip the Track job tests follow).
target_include_directories(meshreel_app_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/core/registration)
meshreel_path_definitions(meshreel_app_tests
  MESHREEL_REPO_DIR "${PROJECT_SOURCE_DIR}"
  MESHREEL_APP_TEST_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/data"
  MESHREEL_CLI_EXE "$<TARGET_FILE:meshreel>")
add_dependencies(meshreel_app_tests meshreel)  # the Register tab = CLI test runs the CLI
gtest_discover_tests(meshreel_app_tests PROPERTIES LABELS "app" DISCOVERY_TIMEOUT 300)

add_executable(meshreel_gui_tests gui_test.cpp)
target_include_directories(meshreel_gui_tests SYSTEM PRIVATE ${STB_INCLUDE_DIR})
# meshreel_capture: the record test plays the .oni it made back through OpenNI2 (the stock file driver).
target_link_libraries(meshreel_gui_tests PRIVATE meshreel_core meshreel_capture GTest::gtest_main ${STB_LIBRARY})
target_include_directories(meshreel_gui_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/core/registration)
meshreel_path_definitions(meshreel_gui_tests
  MESHREEL_STUDIO_EXE "$<TARGET_FILE:meshreel-studio>"
  MESHREEL_REPO_DIR "${PROJECT_SOURCE_DIR}"
  MESHREEL_SHARED_DATA_DIR "${MESHREEL_SHARED_DATA_DIR}"
  MESHREEL_APP_TEST_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/data"
  MESHREEL_GUI_TEST_OUT_DIR "${CMAKE_CURRENT_BINARY_DIR}/gui_out")
add_dependencies(meshreel_gui_tests meshreel-studio)
gtest_discover_tests(meshreel_gui_tests PROPERTIES LABELS "gui" COST 20 TIMEOUT 600 DISCOVERY_TIMEOUT 300)  # first: see tests/cli
