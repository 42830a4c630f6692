cmake_minimum_required(VERSION 3.16)
project(cntdem VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(CNTDEM_BUILD_TESTS "Build the GoogleTest suite" ON)

# Kokkos: an installed one (Kokkos_ROOT / CMAKE_PREFIX_PATH), e.g. the 3.4.01
# that scripts/setup.sh builds from Debian's trilinos source, or a 4.x.
find_package(Kokkos REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(nlohmann_json REQUIRED)
find_package(tomlplusplus REQUIRED)
message(STATUS "Kokkos ${Kokkos_VERSION}, devices: ${Kokkos_DEVICES}")

# CUDA build (scripts/build.sh --cuda): the compiler is Kokkos' nvcc_wrapper.
# The libraries that need no Kokkos (parameters, outputs, scene files) are
# compiled by the host compiler alone (--host-only): faster, and headers such
# as toml++ are not written for nvcc's front end. They carry none of the
# quoted CNTDEM_* -D macros, which nvcc_wrapper's host-only path garbles.
if("CUDA" IN_LIST Kokkos_DEVICES)
  set(CNTDEM_HAS_CUDA ON)
else()
  set(CNTDEM_HAS_CUDA OFF)
endif()
# Host code tuned for this machine's CPU (-march=native: its vector units and instructions), since
# scripts/build.sh compiles on the machine that runs. Off (-DCNTDEM_NATIVE=OFF) for a binary that
# must run on other CPUs, and always off in the CUDA build, whose package runs on the GPU machine's
# CPU. Without contraction into fused multiply-adds and without the superword vectorizer (which
# moved the ring's last bits here), the tuned build gives the same results, bit for bit, as the
# portable one; run.json says which ran ("program": "cpu_tuning").
option(CNTDEM_NATIVE "Tune the host code for this machine's CPU" ON)
if(CNTDEM_NATIVE AND NOT CNTDEM_HAS_CUDA)
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag("-march=native" CNTDEM_COMPILER_HAS_MARCH_NATIVE)
endif()
if(CNTDEM_NATIVE AND NOT CNTDEM_HAS_CUDA AND CNTDEM_COMPILER_HAS_MARCH_NATIVE)
  set(CNTDEM_CPU_TUNING 1)
  add_compile_options(-march=native -ffp-contract=off -fno-tree-slp-vectorize)
  message(STATUS "cntdem host code: tuned for this CPU (-march=native)")
else()
  set(CNTDEM_CPU_TUNING 0)
  message(STATUS "cntdem host code: portable")
endif()

function(cntdem_host_only)
  if(CNTDEM_HAS_CUDA)
    set_source_files_properties(${ARGN} PROPERTIES COMPILE_OPTIONS --host-only)
  endif()
endfunction()

# The git hash is taken at every build, not only at configure time.
add_custom_target(cntdem_git_hash
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -DOUTPUT=${CMAKE_BINARY_DIR}/generated/git_hash.cpp
          -P ${CMAKE_SOURCE_DIR}/cmake/git_hash.cmake
  BYPRODUCTS ${CMAKE_BINARY_DIR}/generated/git_hash.cpp
  COMMENT "git hash")

# The paper's ring scene is compiled in, so `cntdem run` needs no file.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/configs/ring.toml)
file(READ ${CMAKE_SOURCE_DIR}/configs/ring.toml CNTDEM_RING_TOML)
configure_file(${CMAKE_SOURCE_DIR}/src/scene/builtin_ring.hpp.in ${CMAKE_BINARY_DIR}/generated/builtin_ring.hpp @ONLY)

# --- parameterisation (host only, no Kokkos) --------------------------------
add_library(cntdem_params STATIC
  src/params/quadrature.cpp
  src/params/vdw_integrals.cpp
  src/params/vdw_eq2_table.cpp
  src/params/substrate_law.cpp
  src/params/chirality.cpp
  src/params/tube_params.cpp
  src/params/params_report.cpp
  src/params/fig3.cpp)
target_include_directories(cntdem_params PUBLIC ${CMAKE_SOURCE_DIR}/src)

# --- outputs -----------------------------------------------------------------
add_library(cntdem_io STATIC
  src/io/h5md_writer.cpp
  src/io/xdmf_writer.cpp
  src/io/lammps_dump.cpp
  src/io/thermo_log.cpp
  src/io/checkpoint_file.cpp
  src/io/output_folder.cpp)
target_include_directories(cntdem_io PUBLIC ${CMAKE_SOURCE_DIR}/src ${HDF5_INCLUDE_DIRS})
target_link_libraries(cntdem_io PUBLIC ${HDF5_C_LIBRARIES})

# --- scene files (host only, no Kokkos) ---------------------------------------
add_library(cntdem_scene STATIC
  src/effects/effect_catalog.cpp
  src/effects/bonds_effect.cpp
  src/effects/fracture_effect.cpp
  src/effects/rippling_effect.cpp
  src/effects/substrate_effect.cpp
  src/effects/vdw_effect.cpp
  src/effects/local_damping_effect.cpp
  src/effects/viscous_damping_effect.cpp
  src/effects/thermostat_effect.cpp
  src/scene/quantity.cpp
  src/scene/scene_parser.cpp
  src/scene/builtin_scenes.cpp)
target_include_directories(cntdem_scene PUBLIC ${CMAKE_SOURCE_DIR}/src ${CMAKE_SOURCE_DIR}/kernels ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(cntdem_scene PUBLIC cntdem_params tomlplusplus::tomlplusplus)
target_compile_options(cntdem_scene PRIVATE -Wall -Wextra)

# --- builders, analysis, pipeline and the per-backend run loops --------------
add_library(cntdem_core STATIC
  src/system/system_builder.cpp
  src/system/generators.cpp
  src/analysis/bending_analysis.cpp
  src/analysis/tension_analysis.cpp
  src/analysis/bundle_analysis.cpp
  src/analysis/bundle_series.cpp
  src/analysis/ring_analysis.cpp
  src/analysis/vdw_probe.cpp
  src/analysis/vibration_analysis.cpp
  src/run/run_environment.cpp
  ${CMAKE_BINARY_DIR}/generated/git_hash.cpp
  src/run/kokkos_runtime.cpp
  src/run/runner.cpp
  src/run/interrupt.cpp
  src/run/subprocess.cpp
  src/run/backend_serial.cpp
  src/run/backend_openmp.cpp
  src/run/device_info.cpp
  src/run/bandwidth.cpp)
# The CUDA run loop: the same template, instantiated for Kokkos::Cuda when the
# Kokkos found has it (scripts/build.sh --cuda); physics code is unchanged.
if(CNTDEM_HAS_CUDA)
  target_sources(cntdem_core PRIVATE src/run/backend_cuda.cpp)
endif()
# The host-only libraries, from their own source lists (one list per library).
foreach(lib cntdem_params cntdem_io cntdem_scene)
  get_target_property(lib_sources ${lib} SOURCES)
  cntdem_host_only(${lib_sources})
endforeach()
target_include_directories(cntdem_core PUBLIC ${CMAKE_SOURCE_DIR}/src ${CMAKE_SOURCE_DIR}/kernels
                           ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(cntdem_core PUBLIC cntdem_scene cntdem_params cntdem_io Kokkos::kokkos Eigen3::Eigen
                      nlohmann_json::nlohmann_json tomlplusplus::tomlplusplus)
add_dependencies(cntdem_core cntdem_git_hash)
target_compile_definitions(cntdem_core PUBLIC
  CNTDEM_VERSION="${PROJECT_VERSION}" CNTDEM_NATIVE_CPU=${CNTDEM_CPU_TUNING}
  CNTDEM_TOOLS_DIR="${CMAKE_SOURCE_DIR}/tools" CNTDEM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
target_compile_options(cntdem_core PRIVATE -Wall -Wextra)

add_executable(cntdem src/main.cpp)
target_link_libraries(cntdem PRIVATE cntdem_core)

if(CNTDEM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# --- long stability studies (perf/stability/case0*.sh build it on demand) ----
add_executable(bond_integrator_cases EXCLUDE_FROM_ALL perf/stability/bond_integrator_cases.cpp)
target_include_directories(bond_integrator_cases PRIVATE ${CMAKE_SOURCE_DIR}/tests)
target_link_libraries(bond_integrator_cases PRIVATE cntdem_core)
set_target_properties(bond_integrator_cases PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/perf)
# stability case 11, [precision] forces (perf/stability/case11_precision.sh builds it on demand)
add_executable(precision_case EXCLUDE_FROM_ALL perf/stability/precision_case.cpp)
target_include_directories(precision_case PRIVATE ${CMAKE_SOURCE_DIR}/tests)
target_link_libraries(precision_case PRIVATE cntdem_core)
set_target_properties(precision_case PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/perf)
