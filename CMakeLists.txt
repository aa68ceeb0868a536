cmake_minimum_required(VERSION 3.21)
project(splatsim VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Which Kokkos execution space the engine runs on. "default" takes Kokkos' default
# (the first device backend the install was built with, else OpenMP, else Serial).
set(SPLATSIM_BACKEND "default" CACHE STRING "default | serial | openmp | cuda | hip")
set_property(CACHE SPLATSIM_BACKEND PROPERTY STRINGS default serial openmp cuda hip)
option(SPLATSIM_SINGLE_PRECISION "Simulate in float instead of double" OFF)
option(SPLATSIM_BUILD_TESTS "Build the GoogleTest suite" ON)
option(SPLATSIM_BUILD_BENCH "Build the benchmark programs" ON)
# Host code compiled for the building machine's instruction set (AVX2 / AVX-512, FMA): the MPM
# particle loops gain from it (docs/performance.md). Turn off for binaries that must run on
# other CPUs; CUDA and HIP builds ignore it.
option(SPLATSIM_NATIVE_ARCH "Compile host code with -march=native" OFF)
# The sanitize preset (scripts/sanitize.sh): everything built with AddressSanitizer and
# UndefinedBehaviorSanitizer (a report aborts), and with SPLATSIM_BUILD_FUZZ (clang only) the
# libFuzzer targets of fuzz/, for which every object also carries libFuzzer's coverage hooks.
option(SPLATSIM_SANITIZE "Build with -fsanitize=address,undefined" OFF)
option(SPLATSIM_BUILD_FUZZ "Build the libFuzzer targets of fuzz/ (clang, needs SPLATSIM_SANITIZE)" OFF)
if(SPLATSIM_SANITIZE)
  set(_san -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  if(SPLATSIM_BUILD_FUZZ)
    if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
      message(FATAL_ERROR "SPLATSIM_BUILD_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++-14")
    endif()
    list(APPEND _san -fsanitize=fuzzer-no-link)
  endif()
  add_compile_options(${_san})
  add_link_options(-fsanitize=address,undefined)
elseif(SPLATSIM_BUILD_FUZZ)
  message(FATAL_ERROR "SPLATSIM_BUILD_FUZZ needs SPLATSIM_SANITIZE=ON (use the sanitize preset)")
endif()

# Solvers and couplers in this build, each ON by default. A solver is the folder
# src/solvers/<name>/; a coupler the folder src/couplers/<name>/, built only when it and every
# solver it joins are on (SPLATSIM_COUPLER_SOLVERS_<name>: a new coupler folder adds its line).
# A scene naming a solver left out gets a bad-input error that names the option to turn on.
# Code tests `#if SPLATSIM_WITH_<NAME>` (always defined, 0 or 1).
option(SPLATSIM_WITH_MPM "Build the MPM solver (src/solvers/mpm)" ON)
option(SPLATSIM_WITH_RIGID "Build the articulated rigid-body solver (src/solvers/rigid)" ON)
option(SPLATSIM_WITH_XPBD "Build the XPBD solver: cloth (src/solvers/xpbd)" ON)
option(SPLATSIM_WITH_SPH "Build the SPH fluid solver (src/solvers/sph)" ON)
set(SPLATSIM_SOLVER_NAMES mpm rigid xpbd sph)
set(SPLATSIM_COUPLER_SOLVERS_sdf_impulse mpm rigid)
set(SPLATSIM_COUPLER_SOLVERS_sdf_impulse_sph sph rigid)
set(SPLATSIM_COUPLER_SOLVERS_position_projection xpbd rigid)
# grid_exchange joins mpm with sph and with xpbd: it registers the pairs whose solver is built.
set(SPLATSIM_COUPLER_SOLVERS_grid_exchange mpm)
file(GLOB _coupler_dirs LIST_DIRECTORIES true ${PROJECT_SOURCE_DIR}/src/couplers/*)
set(SPLATSIM_COUPLER_NAMES)
foreach(_dir ${_coupler_dirs})
  if(IS_DIRECTORY ${_dir})
    get_filename_component(_c ${_dir} NAME)
    list(APPEND SPLATSIM_COUPLER_NAMES ${_c})
  endif()
endforeach()
foreach(_s ${SPLATSIM_SOLVER_NAMES})
  string(TOUPPER ${_s} _uc)
  if(SPLATSIM_WITH_${_uc})
    add_compile_definitions(SPLATSIM_WITH_${_uc}=1)
  else()
    add_compile_definitions(SPLATSIM_WITH_${_uc}=0)
  endif()
endforeach()
foreach(_c ${SPLATSIM_COUPLER_NAMES})
  string(TOUPPER ${_c} _uc)
  option(SPLATSIM_WITH_${_uc} "Build the ${_c} coupler (src/couplers/${_c})" ON)
  if(NOT DEFINED SPLATSIM_COUPLER_SOLVERS_${_c})
    message(FATAL_ERROR "src/couplers/${_c}/: name the solvers it joins in CMakeLists.txt "
                        "(set(SPLATSIM_COUPLER_SOLVERS_${_c} <solver> <solver>))")
  endif()
  set(SPLATSIM_HAVE_COUPLER_${_c} ${SPLATSIM_WITH_${_uc}})
  foreach(_s ${SPLATSIM_COUPLER_SOLVERS_${_c}})
    string(TOUPPER ${_s} _suc)
    if(NOT SPLATSIM_WITH_${_suc})
      set(SPLATSIM_HAVE_COUPLER_${_c} OFF)
    endif()
  endforeach()
  if(SPLATSIM_HAVE_COUPLER_${_c})
    add_compile_definitions(SPLATSIM_WITH_${_uc}=1)
  else()
    add_compile_definitions(SPLATSIM_WITH_${_uc}=0)
  endif()
  message(STATUS "splatsim: coupler ${_c} (${SPLATSIM_COUPLER_SOLVERS_${_c}}): ${SPLATSIM_HAVE_COUPLER_${_c}}")
endforeach()
message(STATUS "splatsim: solvers: mpm ${SPLATSIM_WITH_MPM}, rigid ${SPLATSIM_WITH_RIGID}, xpbd ${SPLATSIM_WITH_XPBD}, sph ${SPLATSIM_WITH_SPH}")

# Tests and benches that need a solver or coupler this build left out are not built. Found by
# the file's includes (solvers/<name>/..., couplers/<name>/...); a file that only runs scenes of
# a solver (no include of it) lists its name (no extension) in SPLATSIM_SCENES_NEED_<solver>.
# Objects without `solver` are MPM objects, so most scene-level tests need mpm.
set(SPLATSIM_SCENES_NEED_mpm test_cli_bad_input test_shipped_scenes test_splat_transform_interop
    test_rigid_scene test_scene test_scene_keys test_world)
set(SPLATSIM_SCENES_NEED_rigid test_cli_bad_input test_shipped_scenes test_hdf5_state test_scene
    test_scene_keys test_world)
set(SPLATSIM_SCENES_NEED_xpbd test_shipped_scenes)  # scenes/cloth_over_dome.toml
set(SPLATSIM_SCENES_NEED_sph test_shipped_scenes)  # scenes/dam_break_pillar.toml
function(splatsim_needs_missing_solver src result)
  get_filename_component(_name ${src} NAME_WE)
  file(READ ${src} _text)
  set(_missing FALSE)
  foreach(_s ${SPLATSIM_SOLVER_NAMES})
    string(TOUPPER ${_s} _uc)
    if(NOT SPLATSIM_WITH_${_uc})
      list(FIND SPLATSIM_SCENES_NEED_${_s} ${_name} _listed)
      if(_text MATCHES "solvers/${_s}/" OR NOT _listed EQUAL -1)
        set(_missing TRUE)
      endif()
    endif()
  endforeach()
  foreach(_c ${SPLATSIM_COUPLER_NAMES})
    if(NOT SPLATSIM_HAVE_COUPLER_${_c} AND _text MATCHES "couplers/${_c}/")
      set(_missing TRUE)
    endif()
  endforeach()
  set(${result} ${_missing} PARENT_SCOPE)
endfunction()

find_package(Kokkos REQUIRED)
message(STATUS "splatsim: Kokkos ${Kokkos_VERSION} from ${Kokkos_DIR}")
message(STATUS "splatsim: Kokkos backends: ${Kokkos_DEVICES}")
string(TOUPPER "${SPLATSIM_BACKEND}" _backend_uc)
if(NOT SPLATSIM_BACKEND STREQUAL "default")
  list(FIND Kokkos_DEVICES "${_backend_uc}" _has_backend)
  if(_has_backend EQUAL -1)
    message(FATAL_ERROR "SPLATSIM_BACKEND=${SPLATSIM_BACKEND}, but this Kokkos has only: ${Kokkos_DEVICES}. "
                        "Point Kokkos_ROOT at a Kokkos built with that backend (see README.md).")
  endif()
endif()
message(STATUS "splatsim: engine execution space: ${SPLATSIM_BACKEND}")
if(SPLATSIM_NATIVE_ARCH AND NOT SPLATSIM_BACKEND MATCHES "^(cuda|hip)$")
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag(-march=native SPLATSIM_HAVE_MARCH_NATIVE)
  if(SPLATSIM_HAVE_MARCH_NATIVE)
    add_compile_options(-march=native -ffp-contract=off)
  endif()
  message(STATUS "splatsim: -march=native: ${SPLATSIM_HAVE_MARCH_NATIVE}")
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(PkgConfig REQUIRED)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(embree 3 REQUIRED)
find_package(assimp REQUIRED)

# Header-only device code: backends/ (what changes with the build) and kernels/.
add_library(splatsim_kernels INTERFACE)
target_include_directories(splatsim_kernels INTERFACE ${PROJECT_SOURCE_DIR})
target_link_libraries(splatsim_kernels INTERFACE Kokkos::kokkos)
target_compile_definitions(splatsim_kernels INTERFACE
  SPLATSIM_BACKEND_${_backend_uc}=1
  $<$<BOOL:${SPLATSIM_SINGLE_PRECISION}>:SPLATSIM_SINGLE_PRECISION=1>)

add_subdirectory(src)
if(SPLATSIM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SPLATSIM_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(SPLATSIM_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
