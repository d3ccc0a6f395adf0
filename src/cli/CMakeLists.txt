file(GLOB MESHREEL_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)

# The web player (web/), compiled in for `meshreel export --format html|web`.
file(GLOB_RECURSE MESHREEL_WEB_FILES CONFIGURE_DEPENDS RELATIVE ${MESHREEL_SOURCE_DIR}/web ${MESHREEL_SOURCE_DIR}/web/*)
list(SORT MESHREEL_WEB_FILES)
list(TRANSFORM MESHREEL_WEB_FILES PREPEND ${MESHREEL_SOURCE_DIR}/web/ OUTPUT_VARIABLE _web_paths)
string(REPLACE ";" "|" _web_list "${MESHREEL_WEB_FILES}")
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp
  COMMAND ${CMAKE_COMMAND} -DROOT=${MESHREEL_SOURCE_DIR} -DFILES=${_web_list} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_web.cmake
  DEPENDS ${_web_paths} ${CMAKE_CURRENT_SOURCE_DIR}/embed_web.cmake
  COMMENT "Embedding the web player (web/)"
  VERBATIM)

add_executable(meshreel ${MESHREEL_CLI_SOURCES} ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp)
target_include_directories(meshreel PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(meshreel PRIVATE meshreel_core meshreel_capture meshreel_reconstruct)
meshreel_path_definitions(meshreel MESHREEL_SOURCE_DIR "${MESHREEL_SOURCE_DIR}")
target_link_libraries(meshreel PRIVATE nlohmann_json::nlohmann_json)
