# meshreel_capture: depth sources behind one interface (OpenNI2 device, .oni, image sequences, the virtual
# sensor driver), static scanning and recording. The only target that includes OpenNI.
find_path(OPENNI2_INCLUDE_DIR OpenNI.h PATH_SUFFIXES openni2 REQUIRED)
find_library(OPENNI2_LIB OpenNI2 REQUIRED)
find_library(USB1_LIB usb-1.0 REQUIRED)

# Position-independent pieces shared by the capture library and the virtual driver (no OpenNI calls).
add_library(meshreel_capture_base STATIC depth_source.cpp rgbd_folder.cpp virtual_driver/virtual_sensor.cpp)
set_property(TARGET meshreel_capture_base PROPERTY POSITION_INDEPENDENT_CODE ON)
target_include_directories(meshreel_capture_base PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(meshreel_capture_base PUBLIC meshreel_core)

# The virtual sensor as an OpenNI2 driver. OpenNI loads drivers by the name lib<name>.so.0 from its own
# folder; reexec_with_private_openni links this file into a private driver folder.
add_library(MeshReelVirtual SHARED virtual_driver/driver.cpp)
target_include_directories(MeshReelVirtual SYSTEM PRIVATE ${OPENNI2_INCLUDE_DIR})
target_link_libraries(MeshReelVirtual PRIVATE meshreel_capture_base)
set_target_properties(MeshReelVirtual PROPERTIES SOVERSION 0 VERSION 0 CXX_VISIBILITY_PRESET hidden
                                                 LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/virtual_driver)
target_link_options(MeshReelVirtual PRIVATE -Wl,--exclude-libs,ALL -Wl,--no-undefined)

add_library(meshreel_capture STATIC open_source.cpp openni_source.cpp openni_env.cpp depth_scan.cpp take.cpp live_capture.cpp)
target_include_directories(meshreel_capture SYSTEM PRIVATE ${OPENNI2_INCLUDE_DIR})
target_link_libraries(meshreel_capture PUBLIC meshreel_capture_base PRIVATE meshreel_reconstruct ${OPENNI2_LIB} ${USB1_LIB} ${CMAKE_DL_LIBS})
meshreel_path_definitions(meshreel_capture
  MESHREEL_VIRTUAL_DRIVER_PATH "$<TARGET_FILE_DIR:MeshReelVirtual>/libMeshReelVirtual.so.0")
add_dependencies(meshreel_capture MeshReelVirtual)
