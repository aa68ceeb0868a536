# Host code: everything in src/ but the CLI entry point is the engine library, splatsim_core.
#
# Host-only sources (splatsim_host, folded into splatsim_core) are compiled by the host compiler
# only, never by nvcc: toml++ (and other host libraries' headers) do not survive nvcc. They must not
# include Kokkos, directly or through a header (nothing from kernels/ or backends/, no header that
# pulls those in): splatsim_host does not link Kokkos, so such an include fails in every build,
# OpenMP included, and the classification cannot rot unnoticed.
# Classifying a new file: a .cpp under a folder in SPLATSIM_HOST_ONLY_DIRS is host-only; elsewhere
# list it in SPLATSIM_HOST_ONLY_FILES if it uses a host-only library (toml++, assimp, ...) and
# includes no Kokkos header. Everything else (kernels' drivers, solvers, couplers, anything that
# includes Kokkos) goes through the Kokkos compiler (nvcc_wrapper for CUDA) by default.
set(SPLATSIM_HOST_ONLY_DIRS scene io)
set(SPLATSIM_HOST_ONLY_FILES assets/mesh.cpp assets/mesh_info.cpp)

file(GLOB_RECURSE SPLATSIM_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp
     ${PROJECT_SOURCE_DIR}/backends/embree/*.cpp)
list(FILTER SPLATSIM_CORE_SOURCES EXCLUDE REGEX ".*/cli/main\\.cpp$")
# Solvers and couplers switched off (options in the top CMakeLists.txt) leave their folders out,
# but for the files other solvers use (SPLATSIM_SOLVER_SHARED_<name>): the rigid solver takes its
# static colliders' SDFs from mpm_colliders and the fill cell size of splat bodies from [mpm]
# (mpm_keys; with MPM off its defaults, as the [mpm] table is then unknown).
set(SPLATSIM_SOLVER_SHARED_mpm solvers/mpm/mpm_colliders.cpp solvers/mpm/mpm_keys.cpp)
foreach(_s ${SPLATSIM_SOLVER_NAMES})
  string(TOUPPER ${_s} _uc)
  if(NOT SPLATSIM_WITH_${_uc})
    set(_keep)
    foreach(_f ${SPLATSIM_SOLVER_SHARED_${_s}})
      list(APPEND _keep ${CMAKE_CURRENT_SOURCE_DIR}/${_f})
    endforeach()
    list(FILTER SPLATSIM_CORE_SOURCES EXCLUDE REGEX "/src/solvers/${_s}/")
    list(APPEND SPLATSIM_CORE_SOURCES ${_keep})
  endif()
endforeach()
# Likewise a coupler's files another coupler uses (SPLATSIM_COUPLER_SHARED_<name>): the rigid <->
# SPH coupler reads the [coupling.sdf_impulse] table of the rigid <-> MPM one.
set(SPLATSIM_COUPLER_SHARED_sdf_impulse couplers/sdf_impulse/sdf_impulse_keys.cpp)
foreach(_c ${SPLATSIM_COUPLER_NAMES})
  if(NOT SPLATSIM_HAVE_COUPLER_${_c})
    list(FILTER SPLATSIM_CORE_SOURCES EXCLUDE REGEX "/src/couplers/${_c}/")
    foreach(_f ${SPLATSIM_COUPLER_SHARED_${_c}})
      list(APPEND SPLATSIM_CORE_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/${_f})
    endforeach()
  endif()
endforeach()
set(SPLATSIM_HOST_SOURCES)
foreach(_dir ${SPLATSIM_HOST_ONLY_DIRS})
  file(GLOB_RECURSE _host CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${_dir}/*.cpp)
  list(APPEND SPLATSIM_HOST_SOURCES ${_host})
endforeach()
foreach(_file ${SPLATSIM_HOST_ONLY_FILES})
  list(APPEND SPLATSIM_HOST_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/${_file})
endforeach()
list(REMOVE_ITEM SPLATSIM_CORE_SOURCES ${SPLATSIM_HOST_SOURCES})

add_library(splatsim_host OBJECT ${SPLATSIM_HOST_SOURCES})
target_include_directories(splatsim_host PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
find_package(PNG REQUIRED)  # src/io/png_image.cpp (Debian libpng-dev)
target_link_libraries(splatsim_host PUBLIC Eigen3::Eigen hdf5::hdf5 PkgConfig::TOMLPP
                      nlohmann_json::nlohmann_json assimp::assimp PNG::PNG)
# With nvcc_wrapper as CMAKE_CXX_COMPILER (the cuda preset) these go straight to its host compiler.
# With a plain host compiler and Kokkos' launch-compiler rule, they are not launched through
# nvcc_wrapper anyway, as they do not link Kokkos.
get_filename_component(_cxx_name "${CMAKE_CXX_COMPILER}" NAME)
if(_cxx_name STREQUAL "nvcc_wrapper")
  target_compile_options(splatsim_host PRIVATE --host-only)
endif()

add_library(splatsim_core STATIC ${SPLATSIM_CORE_SOURCES})
find_package(tinyxml2 CONFIG REQUIRED)  # src/rigid/mjcf_loader.cpp
target_link_libraries(splatsim_core PRIVATE tinyxml2::tinyxml2)
target_include_directories(splatsim_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# Linking the object library puts its objects into splatsim_core (and passes its usage on).
target_link_libraries(splatsim_core PUBLIC splatsim_host splatsim_kernels Eigen3::Eigen hdf5::hdf5
                      PkgConfig::TOMLPP nlohmann_json::nlohmann_json embree assimp::assimp)
target_compile_definitions(splatsim_core PUBLIC SPLATSIM_VERSION="${PROJECT_VERSION}")

add_executable(splatsim cli/main.cpp)
target_link_libraries(splatsim PRIVATE splatsim_core CLI11::CLI11)
# URDF (src/rigid/urdf_loader.cpp): Debian's liburdfdom-dev, CMake config urdfdom.
find_package(urdfdom CONFIG REQUIRED)
target_link_libraries(splatsim_core PRIVATE urdfdom::urdfdom_model)
