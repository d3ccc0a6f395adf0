file(GLOB MESHREEL_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(meshreel ${MESHREEL_CLI_SOURCES})
target_link_libraries(meshreel PRIVATE meshreel_core meshreel_capture meshreel_reconstruct)
target_compile_definitions(meshreel PRIVATE MESHREEL_SOURCE_DIR="${MESHREEL_SOURCE_DIR}")
