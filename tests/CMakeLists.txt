find_package(GTest REQUIRED)
include(GoogleTest)

# Real public data lives beside the repository; tests skip with a message when it is absent.
set(MESHREEL_SHARED_DATA_DIR "${MESHREEL_SOURCE_DIR}/../shared/data" CACHE PATH "Folder with the shared real test data")

add_subdirectory(core)
add_subdirectory(cli)
add_subdirectory(capture)
add_subdirectory(reconstruct)
add_subdirectory(fuzz)
if(NOT MESHREEL_SANITIZE)
  add_subdirectory(web)
endif()
if(MESHREEL_BUILD_GUI AND NOT MESHREEL_SANITIZE)
  add_subdirectory(app)
endif()
