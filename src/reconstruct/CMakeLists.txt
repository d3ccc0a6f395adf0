# meshreel_reconstruct: surface reconstruction backends that are too big for meshreel_core. Today the
# screened Poisson solver of Open3D 0.16 (Debian's libopen3d-dev, ~40 MiB of packages with VTK, Filament and
# Embree as dependencies of the shared library); see docs/benchmarks-repair.md for why not CGAL's.
add_library(meshreel_reconstruct STATIC ${CMAKE_CURRENT_SOURCE_DIR}/poisson.cpp)
target_link_libraries(meshreel_reconstruct PUBLIC meshreel_core)
if(Open3D_FOUND)
  target_link_libraries(meshreel_reconstruct PRIVATE Open3D::Open3D)
  target_compile_definitions(meshreel_reconstruct PRIVATE MESHREEL_HAVE_OPEN3D=1)
else()
  target_compile_definitions(meshreel_reconstruct PRIVATE MESHREEL_HAVE_OPEN3D=0)
endif()
