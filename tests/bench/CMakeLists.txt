# Benchmarks (option MESHREEL_BUILD_BENCH; not part of scripts/test). The CGAL comparison is compiled only
# when CGAL is found, and only in repair_bench.cpp, because CGAL's headers are slow to compile.
find_package(CGAL CONFIG QUIET)
add_executable(repair_bench repair_bench.cpp)
target_link_libraries(repair_bench PRIVATE meshreel_reconstruct)
target_include_directories(repair_bench PRIVATE ${MESHREEL_SOURCE_DIR}/src/core ${MESHREEL_SOURCE_DIR}/tests/core/repair)
target_compile_definitions(repair_bench PRIVATE MESHREEL_SHARED_DATA_DIR="${MESHREEL_SOURCE_DIR}/../shared/data")
if(CGAL_FOUND)
  target_link_libraries(repair_bench PRIVATE CGAL::CGAL)
  target_compile_definitions(repair_bench PRIVATE MESHREEL_HAVE_CGAL=1)
  if(MESHREEL_BUILD_TESTS)
    # Hole filling must match CGAL's triangulate_refine_and_fair_hole (exit code 1 when it does not).
    add_test(NAME repair_bench.holes_match_cgal COMMAND repair_bench --holes --check)
    set_tests_properties(repair_bench.holes_match_cgal PROPERTIES LABELS bench TIMEOUT 300)
  endif()
else()
  message(STATUS "CGAL not found: repair_bench runs without the CGAL comparison")
endif()
