# meshreel_render: the only library that calls OpenGL. It never creates a window or context (the app
# does), so it needs no GLFW.
find_package(OpenGL REQUIRED)
find_package(glm REQUIRED)
find_path(STB_INCLUDE_DIR stb_image.h PATH_SUFFIXES stb REQUIRED)
find_library(STB_LIBRARY stb REQUIRED)

add_library(meshreel_render STATIC
  camera.cpp
  colormap.cpp
  crop_gizmo.cpp
  gpu_animation.cpp
  gpu_mesh.cpp
  renderer.cpp
  shader_program.cpp
  texture.cpp)
target_include_directories(meshreel_render PUBLIC ${MESHREEL_SOURCE_DIR}/include)
target_include_directories(meshreel_render SYSTEM PRIVATE ${STB_INCLUDE_DIR})
target_link_libraries(meshreel_render PUBLIC meshreel_core glm::glm PRIVATE OpenGL::GL ${STB_LIBRARY})
meshreel_path_definitions(meshreel_render MESHREEL_SHADER_DIR "${MESHREEL_SOURCE_DIR}/shaders")

install(DIRECTORY ${MESHREEL_SOURCE_DIR}/shaders/ DESTINATION share/meshreel/shaders)
