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
