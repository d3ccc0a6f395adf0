# Fuzz harnesses for every reader (docs/reliability.md). With MESHREEL_FUZZ (clang; scripts/fuzz) each links
# libFuzzer's main for the long runs; otherwise replay_main.cpp, and ctest's Fuzz.* replays the committed
# corpus and every crash found so far (label "sanitize" in the sanitizer build, which is where it matters).
set(MESHREEL_FUZZ_READERS obj ply gltf pc2 3ba depth_image point_file vsensor text photo_set arkit_csv project rgbd_folder)
set(MESHREEL_FUZZ_READERS ${MESHREEL_FUZZ_READERS} PARENT_SCOPE)
set(_labels fuzz)
if(MESHREEL_SANITIZE)
  set(_labels sanitize)
endif()
foreach(r IN LISTS MESHREEL_FUZZ_READERS)
  if(MESHREEL_FUZZ)
    add_executable(fuzz_${r} fuzz_${r}.cpp)
    target_link_options(fuzz_${r} PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(fuzz_${r} fuzz_${r}.cpp replay_main.cpp)
    add_test(NAME Fuzz.${r}ReplaysItsCorpusAndCrashes
             COMMAND fuzz_${r} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${r} ${CMAKE_CURRENT_SOURCE_DIR}/crashes/${r})
    set_tests_properties(Fuzz.${r}ReplaysItsCorpusAndCrashes PROPERTIES LABELS "${_labels}" TIMEOUT 300)
  endif()
  target_link_libraries(fuzz_${r} PRIVATE meshreel_core meshreel_capture_base meshreel_opencv)
  target_include_directories(fuzz_${r} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${MESHREEL_SOURCE_DIR}/src/capture)
endforeach()
