# meshreel_capture: depth sources behind one interface (OpenNI2 device, .oni, image sequences, the virtual
# sensor driver). Filled by the capture issue; the target exists so that layers link the same way now.
add_library(meshreel_capture INTERFACE)
target_link_libraries(meshreel_capture INTERFACE meshreel_core)
