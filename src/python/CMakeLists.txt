# The Python module: coadm._coadm (pybind11, Debian's python3-dev and
# pybind11-dev) and the coadm package beside it, in build/python/coadm/
# (PYTHONPATH=build/python). Built by the project's build; tested by
# tests/python (python3-pytest).
set(PYBIND11_FINDPYTHON ON)
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)
# NO_EXTRAS: no link-time optimization (a serial LTO link costs minutes here).
pybind11_add_module(coadm_python MODULE NO_EXTRAS module.cpp)
set_target_properties(coadm_python PROPERTIES OUTPUT_NAME _coadm
                      LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python/coadm)
target_link_libraries(coadm_python PRIVATE coadm_eval coadm_metrics coadm_sim)
coadm_warnings(coadm_python)
file(GLOB coadm_python_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/python/coadm/*.py)
add_custom_command(TARGET coadm_python POST_BUILD
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${coadm_python_sources} ${PROJECT_BINARY_DIR}/python/coadm/
  COMMENT "Copying the coadm Python package")
set(COADM_PYTHON ${Python3_EXECUTABLE} CACHE INTERNAL "the interpreter of the Python module")
