# The `derivlab` Python module (pybind11) for Debian's python3: import it from the build tree with
# PYTHONPATH=build/python. Built only when pybind11 and the interpreter's headers are found.
set(DERIVLAB_PYTHON /usr/bin/python3 CACHE FILEPATH "The Python interpreter the module is built for")
set(Python3_EXECUTABLE ${DERIVLAB_PYTHON})
find_package(Python3 COMPONENTS Interpreter Development.Module QUIET)
if(Python3_FOUND)
  find_package(pybind11 2.6 CONFIG QUIET)
endif()
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(STATUS "derivlab Python module: not built (needs pybind11-dev and python3-dev for "
                 "${DERIVLAB_PYTHON})")
  return()
endif()

pybind11_add_module(derivlab_python MODULE derivlab_python.cpp)
set_target_properties(derivlab_python PROPERTIES OUTPUT_NAME derivlab
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
target_link_libraries(derivlab_python PRIVATE derivlab::estimator derivlab::analysis
                      derivlab::text derivlab::version)
# A shared object: the static libraries it links must be position independent.
set_property(TARGET derivlab_analysis derivlab_chen derivlab_plot derivlab_pendulum
             PROPERTY POSITION_INDEPENDENT_CODE ON)
# The type stub beside the module, for editors and type checkers.
add_custom_command(TARGET derivlab_python POST_BUILD
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/derivlab.pyi
          ${CMAKE_BINARY_DIR}/python/derivlab.pyi)

# `cmake --build build --target derivlab_python_speed`: bench/python/speed.py on 10^6 samples,
# derivlab beside scipy (a benchmark to read; needs python3-scipy).
add_custom_target(derivlab_python_speed
  COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${CMAKE_BINARY_DIR}/python
          ${DERIVLAB_PYTHON} ${PROJECT_SOURCE_DIR}/bench/python/speed.py
  DEPENDS derivlab_python USES_TERMINAL VERBATIM)

if(DERIVLAB_BUILD_TESTS)
  execute_process(COMMAND ${DERIVLAB_PYTHON} -c "import pytest, numpy, scipy"
                  RESULT_VARIABLE derivlab_python_test_deps OUTPUT_QUIET ERROR_QUIET)
  if(derivlab_python_test_deps EQUAL 0)
    add_test(NAME derivlab_python_tests
             COMMAND ${DERIVLAB_PYTHON} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
    set_tests_properties(derivlab_python_tests PROPERTIES LABELS "unit;python" TIMEOUT 300
                         ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python")
    # The speed benchmark on a small size, for its agreement check only (no timing is judged).
    add_test(NAME derivlab_python_speed_check
             COMMAND ${DERIVLAB_PYTHON} ${PROJECT_SOURCE_DIR}/bench/python/speed.py
                     --samples 5000 --loop-samples 500 --repeats 1)
    set_tests_properties(derivlab_python_speed_check PROPERTIES LABELS "unit;python" TIMEOUT 120
                         ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python")
  else()
    message(STATUS "derivlab Python tests: not run (needs python3-pytest, python3-numpy and "
                   "python3-scipy for ${DERIVLAB_PYTHON})")
  endif()
endif()
