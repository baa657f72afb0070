# Fuzz targets of the decoders that read outside data (issue 23): one
# LLVMFuzzerTestOneInput per file in targets/, each with its seed corpus in
# corpus/<target>/ (real files and messages the project writes, and every
# input a fuzzer ever found a fault with).
#   COADM_FUZZ on (clang, scripts/fuzz.sh): libFuzzer binaries with ASan + UBSan.
#   off (the test suite): the same targets linked to standalone_main.cpp,
#   one test per target running it over its corpus.
set(COADM_FUZZ_TARGETS experience control actor trajectory obj config episodes_csv)
set(fuzz_deps_experience coadm_wire)
set(fuzz_deps_control coadm_wire)
set(fuzz_deps_actor coadm_rl)
set(fuzz_deps_trajectory coadm_sim)
set(fuzz_deps_obj coadm_geometry)
set(fuzz_deps_config coadm_rl coadm_sim coadm_planners)
set(fuzz_deps_episodes_csv coadm_eval)
foreach(t ${COADM_FUZZ_TARGETS})
  add_executable(fuzz_${t} targets/${t}.cpp)
  target_include_directories(fuzz_${t} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(fuzz_${t} PRIVATE ${fuzz_deps_${t}})
  coadm_warnings(fuzz_${t})
  if(COADM_FUZZ)
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  else()
    target_sources(fuzz_${t} PRIVATE standalone_main.cpp)
    add_test(NAME fuzz_corpus_${t} COMMAND fuzz_${t} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t})
    set_tests_properties(fuzz_corpus_${t} PROPERTIES TIMEOUT 300)
  endif()
endforeach()
if(NOT COADM_FUZZ)
  add_executable(fuzz_make_seeds make_seeds.cpp)
  target_link_libraries(fuzz_make_seeds PRIVATE coadm_wire coadm_rl coadm_sim)
  coadm_warnings(fuzz_make_seeds)
endif()
