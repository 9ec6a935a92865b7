cmake_minimum_required(VERSION 3.20)
project(cavg VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(CAVG_NATIVE "Tune for the build machine (-march=native); turn off for portable binaries" ON)
# With CAVG_NATIVE off: the -march of the portable build ("" = the compiler's default, x86-64;
# x86-64-v3 = any AVX2+FMA core). The xsmm backend's GEMM kernels are generated at run time for
# the CPU the binary runs on either way (docs/performance.md).
set(CAVG_MARCH "" CACHE STRING "-march of a build with CAVG_NATIVE=OFF (e.g. x86-64-v3)")
option(CAVG_BUILD_TESTS "Build the GoogleTest suites" ON)
option(CAVG_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer (tools/test.sh: build-asan)" OFF)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(spdlog REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(pugixml REQUIRED)
find_package(Threads REQUIRED)
find_package(CLI11 CONFIG REQUIRED)                # Debian: libcli11-dev (the CLI's flag parser)

# MPI data-parallel training (optional): AUTO enables it when an MPI C library is found.
set(CAVG_MPI AUTO CACHE STRING "MPI data-parallel training: AUTO (when found), ON (required), OFF")
set_property(CACHE CAVG_MPI PROPERTY STRINGS AUTO ON OFF)
set(CAVG_HAVE_MPI OFF)
if(NOT CAVG_MPI STREQUAL "OFF")
  enable_language(C)  # FindMPI's C component (the C API, used from C++) needs it
endif()
if(CAVG_MPI STREQUAL "ON")
  find_package(MPI REQUIRED COMPONENTS C)
  set(CAVG_HAVE_MPI ON)
elseif(NOT CAVG_MPI STREQUAL "OFF")
  find_package(MPI QUIET COMPONENTS C)
  if(MPI_C_FOUND)
    set(CAVG_HAVE_MPI ON)
  endif()
endif()
message(STATUS "cavg: MPI data-parallel training ${CAVG_HAVE_MPI}")

# libsumo (in-process SUMO) ships without a CMake package on Debian.
find_path(LIBSUMO_INCLUDE_DIR libsumo/libsumo.h)
find_library(LIBSUMO_LIBRARY sumocpp)
if(NOT LIBSUMO_INCLUDE_DIR OR NOT LIBSUMO_LIBRARY)
  message(FATAL_ERROR "libsumo not found: install Debian's 'sumo' package (tools/setup.sh does)")
endif()
# libxsmm (optional): the nn.backend: xsmm GEMM kernels, JIT-generated for the CPU at run time.
# Without it the build has the Eigen backend only, and nn.backend: xsmm is a config error.
set(CAVG_XSMM AUTO CACHE STRING "libxsmm GEMM backend (nn.backend: xsmm): AUTO (when found), ON, OFF")
set_property(CACHE CAVG_XSMM PROPERTY STRINGS AUTO ON OFF)
set(CAVG_HAVE_XSMM OFF)
if(NOT CAVG_XSMM STREQUAL "OFF")
  find_path(XSMM_INCLUDE_DIR libxsmm.h)
  find_library(XSMM_LIBRARY xsmm)
  find_library(XSMM_NOBLAS_LIBRARY xsmmnoblas)  # stands in for the BLAS libxsmm's fallback names
  if(XSMM_INCLUDE_DIR AND XSMM_LIBRARY AND XSMM_NOBLAS_LIBRARY)
    set(CAVG_HAVE_XSMM ON)
    add_library(xsmm_imported INTERFACE)
    target_include_directories(xsmm_imported INTERFACE ${XSMM_INCLUDE_DIR})
    target_link_libraries(xsmm_imported INTERFACE ${XSMM_LIBRARY} ${XSMM_NOBLAS_LIBRARY}
                          Threads::Threads ${CMAKE_DL_LIBS} m)
  elseif(CAVG_XSMM STREQUAL "ON")
    message(FATAL_ERROR "CAVG_XSMM=ON but libxsmm was not found (Debian: libxsmm-dev)")
  endif()
endif()
message(STATUS "cavg: libxsmm GEMM backend ${CAVG_HAVE_XSMM}")

add_library(libsumo_imported SHARED IMPORTED)
set_target_properties(libsumo_imported PROPERTIES
  IMPORTED_LOCATION "${LIBSUMO_LIBRARY}"
  INTERFACE_INCLUDE_DIRECTORIES "${LIBSUMO_INCLUDE_DIR}")

add_library(cavg_options INTERFACE)
target_compile_options(cavg_options INTERFACE -Wall -Wextra
  # GCC 12 false positives inside its AVX-512 intrinsics (through Eigen) and std::string.
  $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized -Wno-restrict>)
target_compile_definitions(cavg_options INTERFACE
  CAVG_SOURCE_DIR="${PROJECT_SOURCE_DIR}" CAVG_VERSION="${PROJECT_VERSION}")
if(CAVG_NATIVE)
  target_compile_options(cavg_options INTERFACE -march=native)
elseif(CAVG_MARCH)
  target_compile_options(cavg_options INTERFACE -march=${CAVG_MARCH})
endif()
target_link_libraries(cavg_options INTERFACE Eigen3::Eigen)
if(CAVG_SANITIZE)
  # Every target links cavg_options, so the libraries, the binary and the tests are all
  # instrumented. Undefined behaviour is fatal (no recovery), like an ASan report.
  set(cavg_san -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  target_compile_options(cavg_options INTERFACE ${cavg_san})
  target_link_options(cavg_options INTERFACE ${cavg_san})
endif()

# The include roots of a layer (the build enforces the layering): a layer's target sees its own
# public headers, include/cavg/<layer>/ written "cavg/<layer>/x.hpp", PUBLIC (so every layer above
# it sees them too, through the link), and its private ones, src/<layer>/ written "<layer>/x.hpp",
# PRIVATE (its tests add them, cavg_layer_private_includes). Each root is a directory of the build
# holding one link to the layer's folder, so that no root shows another layer's headers.
# tools/check_layers.py (the ctest code.layers) checks the same graph, read from the
# cavg_layer() lines below, on every include.
function(cavg_layer_root layer kind target)
  set(root ${PROJECT_BINARY_DIR}/layer_include/${layer}/${kind})
  if(kind STREQUAL "public")
    set(link ${root}/cavg/${layer})
    set(dir ${PROJECT_SOURCE_DIR}/include/cavg/${layer})
  else()
    set(link ${root}/${layer})
    set(dir ${PROJECT_SOURCE_DIR}/src/${layer})
  endif()
  if(NOT IS_DIRECTORY ${dir})  # a layer without public headers (cli)
    set(${target} "" PARENT_SCOPE)
    return()
  endif()
  if(NOT IS_SYMLINK ${link})
    get_filename_component(parent ${link} DIRECTORY)
    file(MAKE_DIRECTORY ${parent})
    file(CREATE_LINK ${dir} ${link} SYMBOLIC)
  endif()
  set(${target} ${root} PARENT_SCOPE)
endfunction()

function(cavg_layer_includes target layer)
  cavg_layer_root(${layer} public pub)
  cavg_layer_root(${layer} private priv)
  get_target_property(type ${target} TYPE)
  if(type STREQUAL "INTERFACE_LIBRARY")
    target_include_directories(${target} INTERFACE ${pub})
  else()
    target_include_directories(${target} PUBLIC ${pub} PRIVATE ${priv})
  endif()
endfunction()

# A layer's tests (tests/<layer>/) and its binary (cavg: src/cli/main.cpp) also see its private
# headers.
function(cavg_layer_private_includes target layer)
  cavg_layer_root(${layer} private priv)
  target_include_directories(${target} PRIVATE ${priv})
endfunction()

# One static library per layer, made of every .cpp in src/<layer>/ (but a binary's main.cpp),
# linking the layers it is built on (and only those: check_layers.py reads these lines).
function(cavg_layer name)
  file(GLOB_RECURSE srcs CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/${name}/*.cpp)
  list(FILTER srcs EXCLUDE REGEX "/main\\.cpp$")
  if(srcs)
    add_library(cavg_${name} STATIC ${srcs})
    target_link_libraries(cavg_${name} PUBLIC cavg_options ${ARGN})
  else()  # a layer not written yet
    add_library(cavg_${name} INTERFACE)
    target_link_libraries(cavg_${name} INTERFACE cavg_options ${ARGN})
  endif()
  cavg_layer_includes(cavg_${name} ${name})
endfunction()

cavg_layer(common yaml-cpp spdlog::spdlog nlohmann_json::nlohmann_json)  # errors, config, files, csv, json
cavg_layer(scenario cavg_common pugixml::pugixml)           # pure-data networks + XML writer
cavg_layer(sim cavg_scenario libsumo_imported)              # the only layer that includes libsumo
cavg_layer(env cavg_sim)                                    # multi-agent env, graph, rewards
cavg_layer(nn cavg_common)                                  # layers, Adam, checkpoints
if(CAVG_HAVE_XSMM)  # private: the others ask nn::backend_available() (common: the schema's check)
  target_compile_definitions(cavg_nn PRIVATE CAVG_HAVE_XSMM=1)
  target_compile_definitions(cavg_common PRIVATE CAVG_HAVE_XSMM=1)
  target_link_libraries(cavg_nn PRIVATE xsmm_imported)
endif()
cavg_layer(run cavg_env)                                    # episodes, metrics, space-time, summaries
cavg_layer(suite cavg_common)                               # sweeps, SLURM arrays, reports: no libsumo
cavg_layer(rl cavg_nn cavg_run)                             # buffers, GAE, PPO, policies, trainer
if(CAVG_HAVE_MPI)  # PUBLIC: the CLI and the tests see CAVG_HAVE_MPI and mpi.h too
  target_compile_definitions(cavg_rl PUBLIC CAVG_HAVE_MPI=1)
  target_link_libraries(cavg_rl PUBLIC MPI::MPI_C)
endif()

# libtraci: the session source compiled a second time, against libtracicpp (SUMO in its own
# process over a TraCI socket; drives sumo-gui for `cavg replay`).
find_library(LIBTRACI_LIBRARY tracicpp)
if(NOT LIBTRACI_LIBRARY)
  message(FATAL_ERROR "libtraci not found: install Debian's 'sumo' package (tools/setup.sh does)")
endif()
add_library(libtraci_imported SHARED IMPORTED)
set_target_properties(libtraci_imported PROPERTIES
  IMPORTED_LOCATION "${LIBTRACI_LIBRARY}"
  INTERFACE_INCLUDE_DIRECTORIES "${LIBSUMO_INCLUDE_DIR}")
add_library(cavg_sim_traci STATIC ${PROJECT_SOURCE_DIR}/src/sim/libsumo_session.cpp)
target_compile_definitions(cavg_sim_traci PRIVATE CAVG_SUMO_BACKEND_TRACI=1)
target_link_libraries(cavg_sim_traci PUBLIC cavg_common libtraci_imported)
cavg_layer_includes(cavg_sim_traci sim)

# The command line as a library (the cli tests call cavg::cli::run_main in forked children), and
# the binary, whose main() only calls it. The cli is the top layer: it sees every layer.
cavg_layer(cli cavg_rl cavg_run cavg_suite CLI11::CLI11 Threads::Threads)
target_link_libraries(cavg_cli PUBLIC cavg_sim_traci)  # the replay's TraCI session (sim)
add_executable(cavg ${PROJECT_SOURCE_DIR}/src/cli/main.cpp)
target_link_libraries(cavg PRIVATE cavg_cli)
cavg_layer_private_includes(cavg cli)

if(CAVG_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  # tests/<group>/*.cpp -> one binary test_<group>; each test runs in its own process under ctest,
  # which libsumo (one simulation per process) needs.
  file(GLOB test_groups LIST_DIRECTORIES true ${PROJECT_SOURCE_DIR}/tests/*)
  foreach(dir ${test_groups})
    get_filename_component(group ${dir} NAME)
    if(IS_DIRECTORY ${dir} AND group STREQUAL "mpi")
      # Data-parallel tests: one binary run under `mpirun -np 2` (only when MPI is enabled).
      if(CAVG_HAVE_MPI)
        file(GLOB tsrcs CONFIGURE_DEPENDS ${dir}/*.cpp)
        add_executable(test_mpi ${tsrcs})
        target_link_libraries(test_mpi PRIVATE cavg_rl cavg_run GTest::gtest)
        set(mpi_env "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1")
        set(mpi_flags ${MPIEXEC_PREFLAGS})
        execute_process(COMMAND ${MPIEXEC_EXECUTABLE} --version OUTPUT_VARIABLE mpiexec_version
                        ERROR_QUIET)
        if(mpiexec_version MATCHES "Open MPI|OpenRTE")
          list(APPEND mpi_flags --oversubscribe)  # 2 ranks on fewer cores
        endif()
        add_test(NAME mpi.train_np2 COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 2
                 ${mpi_flags} $<TARGET_FILE:test_mpi>)
        add_test(NAME mpi.cli_np2 COMMAND bash ${dir}/cli_mpi.sh $<TARGET_FILE:cavg> ${PROJECT_SOURCE_DIR}
                 "${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG}" "${mpi_flags}")
        set_tests_properties(mpi.train_np2 mpi.cli_np2 PROPERTIES LABELS mpi TIMEOUT 600
                             ENVIRONMENT "${mpi_env}")
      endif()
    elseif(IS_DIRECTORY ${dir})
      file(GLOB tsrcs CONFIGURE_DEPENDS ${dir}/*.cpp)
      if(tsrcs)
        add_executable(test_${group} ${tsrcs})
        # Link a group only against the layer it tests, so each layer's tests build on their own.
        if(TARGET cavg_${group})
          set(libs cavg_${group})
        elseif(group STREQUAL "sumo")
          set(libs cavg_env)
        else()
          set(libs cavg_rl cavg_run)
        endif()
        target_link_libraries(test_${group} PRIVATE ${libs} GTest::gtest GTest::gtest_main)
        # tests/<layer>/ and tests/<layer>_<part>/ (rl_offpolicy) see their layer's private headers.
        string(REGEX REPLACE "_.*" "" group_layer ${group})
        if(TARGET cavg_${group_layer})
          cavg_layer_private_includes(test_${group} ${group_layer})
        endif()
        if(group STREQUAL "cli")
          target_compile_definitions(test_${group} PRIVATE CAVG_BINARY="$<TARGET_FILE:cavg>")
          add_dependencies(test_${group} cavg)
        endif()
        gtest_discover_tests(test_${group} TEST_PREFIX "${group}." DISCOVERY_TIMEOUT 60
          PROPERTIES LABELS ${group} TIMEOUT 600)
        if(group STREQUAL "suite")
          # The suite layer (sweeps, SLURM arrays, reports) depends on common only: its test
          # binary must not load libsumo.
          add_test(NAME suite.LayerDoesNotLinkLibsumo
                   COMMAND sh -c "! ldd \"$1\" | grep -i sumo" sh $<TARGET_FILE:test_suite>)
          set_tests_properties(suite.LayerDoesNotLinkLibsumo PROPERTIES LABELS suite)
        endif()
      endif()
    endif()
  endforeach()
  # The size limits of the sources: no file over 400 lines, no function over 60
  # (tools/code_size.py, which measures functions with universal-ctags).
  add_test(NAME code.size COMMAND ${PROJECT_SOURCE_DIR}/tools/code_size.py
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(code.size PROPERTIES LABELS code)
  # No include goes up the layers (tools/check_layers.py, which reads the cavg_layer() lines), and
  # the checker fails on a fixture tree that breaks them (tests/code).
  add_test(NAME code.layers COMMAND ${PROJECT_SOURCE_DIR}/tools/check_layers.py
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  add_test(NAME code.layers_selftest
           COMMAND ${PROJECT_SOURCE_DIR}/tests/code/check_layers_test.py)
  set_tests_properties(code.layers code.layers_selftest PROPERTIES LABELS code)
endif()

# The Python module `cavg` (pybind11) and its tests; the sumo-gui replay test; the main job's
# pictures.
include(${PROJECT_SOURCE_DIR}/python/python.cmake)
include(${PROJECT_SOURCE_DIR}/tests/gui/gui.cmake)
include(${PROJECT_SOURCE_DIR}/tests/plots/plots.cmake)
include(${PROJECT_SOURCE_DIR}/tests/slurm/slurm.cmake)
include(${PROJECT_SOURCE_DIR}/tests/probe/probe.cmake)
