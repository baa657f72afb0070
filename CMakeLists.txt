cmake_minimum_required(VERSION 3.25)
project(coadm VERSION 0.1.0 LANGUAGES CXX)

# Options, all prefixed COADM_.
option(COADM_WERROR "Treat compiler warnings as errors (on in CI)" OFF)
option(COADM_BUILD_TESTS "Build the GoogleTest suite" ON)
option(COADM_BUILD_BENCH "Build the Google Benchmark suite" ON)
option(COADM_BUILD_PYTHON "Build the coadm Python module (pybind11)" ON)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# Position-independent code everywhere: the libraries link into the Python
# module (a shared object) as well as into the binary.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(PkgConfig REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)
find_package(Threads REQUIRED)
find_package(NLopt REQUIRED)
find_package(Torch REQUIRED)
# GLPK (Debian libglpk-dev): the reference LP solver that the credit-allocation
# tests and benchmark check the Lagrangian decomposition against (not linked into
# the libraries).
if(COADM_BUILD_TESTS OR COADM_BUILD_BENCH)
  find_path(GLPK_INCLUDE_DIR glpk.h REQUIRED)
  find_library(GLPK_LIBRARY glpk REQUIRED)
  add_library(GLPK::GLPK UNKNOWN IMPORTED)
  set_target_properties(GLPK::GLPK PROPERTIES IMPORTED_LOCATION ${GLPK_LIBRARY}
                        INTERFACE_INCLUDE_DIRECTORIES ${GLPK_INCLUDE_DIR})
endif()

include(cmake/coadm.cmake)

add_subdirectory(src/core)
add_subdirectory(src/geometry)
add_subdirectory(src/sim)
add_subdirectory(src/metrics)
add_subdirectory(src/planners)
add_subdirectory(src/rl)
add_subdirectory(src/onboard)
add_subdirectory(src/edgecloud)
add_subdirectory(src/rl/nets)
add_subdirectory(src/rl/learn)
add_subdirectory(src/eval)
add_subdirectory(src/view)
add_subdirectory(src/cli)
if(COADM_BUILD_PYTHON)
  # Debian's interpreter (python3-dev, pybind11-dev, python3-numpy): another
  # python3 first on PATH would not have them.
  if(NOT Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3)
  endif()
  add_subdirectory(src/python)
endif()

if(COADM_BUILD_TESTS OR COADM_BUILD_BENCH)
  # Bullet: the reference geometry of the tests and benchmarks only.
  pkg_check_modules(BULLET REQUIRED IMPORTED_TARGET bullet)
  add_subdirectory(tests/support)
endif()
if(COADM_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(COADM_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
