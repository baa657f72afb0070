# Helpers shared by every folder: one library target per folder, one test
# executable per test source, the same warnings everywhere.

function(coadm_warnings target)
  # -Wno-restrict: g++ 12 at -O3 reports false -Wrestrict positives inside
  # libstdc++'s std::string operator+ (GCC bug 105329).
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic
                         $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>)
  if(COADM_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

# coadm_add_library(NAME SOURCES... [DEPS targets...])
# Creates coadm_NAME with include root src/ so headers read "sim/world.hpp".
function(coadm_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_library(coadm_${name} STATIC ${ARG_SOURCES})
  # Position-independent: the libraries link into the Python module (a shared
  # object) as well as into the binary. The libtorch ones turn it off again:
  # their precompiled header is shared with test executables, whose flags
  # must match it.
  set_target_properties(coadm_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_include_directories(coadm_${name} PUBLIC ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(coadm_${name} PUBLIC ${ARG_DEPS})
  coadm_warnings(coadm_${name})
endfunction()

# coadm_add_test(SOURCE DEPS...): tests/sim/world_test.cpp -> test binary
# sim_world_test, registered with CTest under the same name.
function(coadm_add_test source)
  file(RELATIVE_PATH rel ${PROJECT_SOURCE_DIR}/tests ${CMAKE_CURRENT_SOURCE_DIR}/${source})
  string(REGEX REPLACE "\\.cpp$" "" stem ${rel})
  string(REPLACE "/" "_" name ${stem})
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(${name} PRIVATE
    COADM_SOURCE_DIR="${PROJECT_SOURCE_DIR}" COADM_BINARY_DIR="${PROJECT_BINARY_DIR}")
  coadm_warnings(${name})
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES TIMEOUT 600)
endfunction()
