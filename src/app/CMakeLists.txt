# meshreel_app_model: the workbench's model (asset store, jobs, log, commands) without ImGui or GL, so
# tests link it headless. meshreel-studio: the window, ImGui panels and the frame loop.
find_package(glfw3 3.3 REQUIRED)
find_package(OpenGL REQUIRED)

add_library(meshreel_app_model STATIC
  commands.cpp
  jobs.cpp
  log.cpp
  options.cpp
  project_session.cpp
  workspace.cpp)
target_include_directories(meshreel_app_model PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# meshreel_capture: the Track job reads a take (.oni, depth images, scans) frame by frame (capture/take.h).
target_link_libraries(meshreel_app_model PUBLIC meshreel_core meshreel_capture Threads::Threads)

# Debian's libimgui-dev ships a static library with every backend inside but no CMake config; only the
# objects referenced (core, GLFW and OpenGL3 backends, std::string helpers) get linked.
find_path(IMGUI_INCLUDE_DIR imgui.h PATH_SUFFIXES imgui REQUIRED)
find_library(IMGUI_LIBRARY NAMES libimgui.a imgui REQUIRED)
add_library(meshreel_imgui INTERFACE)
target_include_directories(meshreel_imgui SYSTEM INTERFACE ${IMGUI_INCLUDE_DIR} ${IMGUI_INCLUDE_DIR}/backends)
target_link_libraries(meshreel_imgui INTERFACE ${IMGUI_LIBRARY} glfw OpenGL::GL ${CMAKE_DL_LIBS})

add_executable(meshreel-studio
  main.cpp
  app.cpp
  panels/assets_panel.cpp
  panels/capture_panel.cpp
  panels/compress_panel.cpp
  panels/import_panel.cpp
  panels/log_panel.cpp
  panels/play_panel.cpp
  panels/register_panel.cpp
  panels/viewport_panel.cpp)
target_link_libraries(meshreel-studio PRIVATE meshreel_app_model meshreel_render meshreel_imgui meshreel_capture)
# The Capture tab's defaults point at the bundled sensor spec and recording in the source tree.
meshreel_path_definitions(meshreel-studio MESHREEL_SOURCE_DIR "${PROJECT_SOURCE_DIR}")

install(TARGETS meshreel-studio RUNTIME DESTINATION bin)
