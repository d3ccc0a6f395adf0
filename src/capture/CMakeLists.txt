# meshreel_capture: depth sources behind one interface (OpenNI2 device, .oni, image sequences, the virtual
# sensor driver). The only layer that includes OpenNI.
find_path(OPENNI2_INCLUDE_DIR OpenNI.h PATH_SUFFIXES openni2 REQUIRED)
find_library(OPENNI2_LIBRARY OpenNI2 REQUIRED)
pkg_check_modules(LIBUSB REQUIRED IMPORTED_TARGET libusb-1.0)

file(GLOB_RECURSE MESHREEL_CAPTURE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(meshreel_capture STATIC ${MESHREEL_CAPTURE_SOURCES})
target_include_directories(meshreel_capture SYSTEM PRIVATE ${OPENNI2_INCLUDE_DIR})
target_link_libraries(meshreel_capture PUBLIC meshreel_core PRIVATE ${OPENNI2_LIBRARY} PkgConfig::LIBUSB)
