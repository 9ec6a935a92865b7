# Included by the top-level CMakeLists.txt.
#  - the Python package `cavg` (pybind11 module cavg._core + python/cavg/*.py), built into
#    <build>/python/cavg when pybind11, Python 3 headers and numpy are found (CAVG_PYTHON_MODULE=AUTO,
#    the default; ON requires them, OFF skips it). Debian: pybind11-dev python3-dev python3-numpy.
#  - cavg_env_probe (the C++ env for the Python tests and bench) and <build>/cavg-python, a
#    launcher running that interpreter with the package on PYTHONPATH.
#  - tests: python.* (label python), each test file in its own process.

set(CAVG_PYTHON_MODULE AUTO CACHE STRING "Python module cavg (pybind11): AUTO (when found), ON, OFF")
set_property(CACHE CAVG_PYTHON_MODULE PROPERTY STRINGS AUTO ON OFF)
set(CAVG_HAVE_PYTHON OFF)

# The first python3 on PATH that imports numpy (a python3 without numpy, e.g. a user-installed
# one earlier on PATH, is passed over). -DPython3_EXECUTABLE=... chooses one explicitly.
if(NOT CAVG_PYTHON_MODULE STREQUAL "OFF" AND NOT Python3_EXECUTABLE)
  string(REPLACE ":" ";" _cavg_path "$ENV{PATH}")
  foreach(_dir IN LISTS _cavg_path)
    if(EXISTS "${_dir}/python3")
      execute_process(COMMAND "${_dir}/python3" -c "import numpy" RESULT_VARIABLE _rc
                      OUTPUT_QUIET ERROR_QUIET)
      if(_rc EQUAL 0)
        set(Python3_EXECUTABLE "${_dir}/python3" CACHE FILEPATH "Python for the cavg module")
        break()
      endif()
    endif()
  endforeach()
endif()

if(NOT CAVG_PYTHON_MODULE STREQUAL "OFF")
  find_package(Python3 QUIET COMPONENTS Interpreter Development.Module NumPy)
  if(Python3_FOUND)
    find_package(pybind11 CONFIG QUIET)
  endif()
  if(Python3_FOUND AND pybind11_FOUND)
    set(CAVG_HAVE_PYTHON ON)
  elseif(CAVG_PYTHON_MODULE STREQUAL "ON")
    message(FATAL_ERROR "CAVG_PYTHON_MODULE=ON: needs pybind11, Python 3 headers and numpy "
                        "(Debian: pybind11-dev python3-dev python3-numpy)")
  endif()
endif()
message(STATUS "cavg: Python module ${CAVG_HAVE_PYTHON} ${Python3_EXECUTABLE}")

add_executable(cavg_env_probe ${PROJECT_SOURCE_DIR}/python/env_probe.cpp)
target_link_libraries(cavg_env_probe PRIVATE cavg_env)

if(CAVG_HAVE_PYTHON)
  # The module is a shared object: the layers linked into it are compiled position-independent.
  set_target_properties(cavg_common cavg_scenario cavg_sim cavg_sim_traci cavg_env cavg_nn cavg_run cavg_rl
                        PROPERTIES POSITION_INDEPENDENT_CODE ON)
  set(cavg_py_dir ${PROJECT_BINARY_DIR}/python)
  pybind11_add_module(cavg_python MODULE ${PROJECT_SOURCE_DIR}/python/cavg_module.cpp
                      ${PROJECT_SOURCE_DIR}/python/py_env.cpp
                      ${PROJECT_SOURCE_DIR}/python/py_vector.cpp
                      ${PROJECT_SOURCE_DIR}/python/py_agents.cpp)
  target_link_libraries(cavg_python PRIVATE cavg_rl cavg_run cavg_sim_traci)
  set_target_properties(cavg_python PROPERTIES OUTPUT_NAME _core
                        LIBRARY_OUTPUT_DIRECTORY ${cavg_py_dir}/cavg)
  # The pure-Python part of the package, copied beside the module at build time.
  file(GLOB cavg_py_srcs CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/python/cavg/*.py)
  foreach(src ${cavg_py_srcs})
    get_filename_component(name ${src} NAME)
    add_custom_command(OUTPUT ${cavg_py_dir}/cavg/${name}
                       COMMAND ${CMAKE_COMMAND} -E copy ${src} ${cavg_py_dir}/cavg/${name}
                       DEPENDS ${src})
    list(APPEND cavg_py_out ${cavg_py_dir}/cavg/${name})
  endforeach()
  add_custom_target(cavg_python_files ALL DEPENDS ${cavg_py_out})
  add_dependencies(cavg_python cavg_python_files)
  file(GENERATE OUTPUT ${PROJECT_BINARY_DIR}/cavg-python CONTENT
"#!/bin/sh
# Runs the Python the cavg module was built for, with the module importable.
PYTHONPATH=\"${cavg_py_dir}\${PYTHONPATH:+:\$PYTHONPATH}\" CAVG_ENV_PROBE=\"$<TARGET_FILE:cavg_env_probe>\" exec \"${Python3_EXECUTABLE}\" \"$@\"
" FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
endif()

if(CAVG_BUILD_TESTS AND CAVG_HAVE_PYTHON)
  # One ctest per test file: each runs in its own process (one libsumo env per process).
  file(GLOB cavg_py_tests CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/python/tests/test_*.py)
  list(FILTER cavg_py_tests EXCLUDE REGEX "test_render[.]py$")
  foreach(t ${cavg_py_tests})
    get_filename_component(name ${t} NAME_WE)
    string(REGEX REPLACE "^test_" "" name ${name})
    get_filename_component(module ${t} NAME_WE)
    add_test(NAME python.${name} COMMAND ${Python3_EXECUTABLE} -m unittest -v ${module}
             WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/python/tests)
    set_tests_properties(python.${name} PROPERTIES LABELS python TIMEOUT 600 ENVIRONMENT
      "PYTHONPATH=${cavg_py_dir};CAVG_ENV_PROBE=$<TARGET_FILE:cavg_env_probe>;CAVG_SOURCE_DIR=${PROJECT_SOURCE_DIR};CAVG_BINARY=$<TARGET_FILE:cavg>;CAVG_PIP_BUILD_DIR=${PROJECT_BINARY_DIR}/pip-test")
  endforeach()
  # render(): sumo-gui under a virtual X server (Debian: xvfb xauth).
  find_program(XVFB_RUN xvfb-run)
  if(XVFB_RUN)
    add_test(NAME python.render COMMAND ${XVFB_RUN} -a -s "-screen 0 1280x1024x24"
             ${Python3_EXECUTABLE} -m unittest -v test_render
             WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/python/tests)
    set_tests_properties(python.render PROPERTIES LABELS "python;gui" TIMEOUT 600 ENVIRONMENT
      "PYTHONPATH=${cavg_py_dir};CAVG_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  else()
    message(STATUS "cavg: python.render not registered (xvfb-run not found; Debian: xvfb xauth)")
  endif()
  # pip install . builds the whole module from the sources (ccache helps on a rerun).
  set_tests_properties(python.pip_install PROPERTIES TIMEOUT 3600)
endif()

# pyflakes over the Python sources (unused names, redefinitions, undefined names), with the
# interpreter the module is built for (Debian's python3-pyflakes, installed by tools/setup.sh).
if(CAVG_HAVE_PYTHON AND CAVG_BUILD_TESTS)
  add_test(NAME code.pyflakes
           COMMAND ${Python3_EXECUTABLE} -m pyflakes python/cavg python/tests tools tests/code
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(code.pyflakes PROPERTIES LABELS code)
endif()
