# The Python module's tests (python3-pytest), its examples and its benchmark
# (a smoke run, as every benchmark), with the module from build/python.
set(py_env "PYTHONPATH=${PROJECT_BINARY_DIR}/python" "COADM_BINARY=$<TARGET_FILE:coadm>"
           "COADM_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
add_test(NAME python_module_test
  COMMAND ${COADM_PYTHON} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
add_test(NAME python_example_fly
  COMMAND ${COADM_PYTHON} ${PROJECT_SOURCE_DIR}/examples/python/fly.py --obstacles 10
          --out ${CMAKE_CURRENT_BINARY_DIR}/fly
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
add_test(NAME python_example_own_learner
  COMMAND ${COADM_PYTHON} ${PROJECT_SOURCE_DIR}/examples/python/train_own_learner.py --iterations 1
          --population 1 --horizon 20 --worlds 2 --threads 1)
add_test(NAME bench_smoke_python_binding
  COMMAND ${COADM_PYTHON} ${PROJECT_SOURCE_DIR}/bench/python_binding.py --steps 20 --repeats 1)
set_tests_properties(python_module_test python_example_fly python_example_own_learner bench_smoke_python_binding
  PROPERTIES ENVIRONMENT "${py_env}" TIMEOUT 600)
