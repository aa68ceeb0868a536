# tests/kernels/*.cpp: written once against SPLATSIM_TEST_EXEC_SPACE, built once per enabled
#   Kokkos backend (test_<name>_<backend>).
# tests/host/*.cpp: engine-level tests on the build's execution space (test_<name>).
find_package(GTest REQUIRED)
add_library(splatsim_test_main STATIC support/main.cpp)
target_link_libraries(splatsim_test_main PUBLIC splatsim_core GTest::gtest)
target_include_directories(splatsim_test_main PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(splatsim_test_main PUBLIC
  SPLATSIM_EXE="$<TARGET_FILE:splatsim>"
  SPLATSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SPLATSIM_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")

set(_test_backends)
foreach(_b SERIAL OPENMP CUDA HIP)
  list(FIND Kokkos_DEVICES ${_b} _found)
  if(NOT _found EQUAL -1)
    list(APPEND _test_backends ${_b})
  endif()
endforeach()

file(GLOB SPLATSIM_KERNEL_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/kernels/*.cpp)
foreach(_src ${SPLATSIM_KERNEL_TESTS})
  get_filename_component(_name ${_src} NAME_WE)
  splatsim_needs_missing_solver(${_src} _skip)
  if(_skip)
    continue()
  endif()
  foreach(_b ${_test_backends})
    string(TOLOWER ${_b} _bl)
    if(_b STREQUAL "SERIAL")
      set(_space "Kokkos::Serial")
    elseif(_b STREQUAL "OPENMP")
      set(_space "Kokkos::OpenMP")
    elseif(_b STREQUAL "CUDA")
      set(_space "Kokkos::Cuda")
    else()
      set(_space "Kokkos::HIP")
    endif()
    add_executable(${_name}_${_bl} ${_src})
    target_link_libraries(${_name}_${_bl} PRIVATE splatsim_test_main)
    target_compile_definitions(${_name}_${_bl} PRIVATE SPLATSIM_TEST_EXEC_SPACE=${_space})
    add_test(NAME ${_name}_${_bl} COMMAND ${_name}_${_bl})
    set_tests_properties(${_name}_${_bl} PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=2;OMP_PROC_BIND=false")
  endforeach()
endforeach()

file(GLOB SPLATSIM_HOST_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/host/*.cpp)
foreach(_src ${SPLATSIM_HOST_TESTS})
  get_filename_component(_name ${_src} NAME_WE)
  splatsim_needs_missing_solver(${_src} _skip)  # CMakeLists.txt: solver and coupler options
  if(_skip)
    message(STATUS "splatsim: ${_name} left out (needs a solver or coupler this build has not)")
    continue()
  endif()
  add_executable(${_name} ${_src})
  target_link_libraries(${_name} PRIVATE splatsim_test_main)
  add_dependencies(${_name} splatsim)
  add_test(NAME ${_name} COMMAND ${_name} WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(${_name} PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=2;OMP_PROC_BIND=false" LABELS host)
  list(APPEND _host_tests ${_name})
endforeach()
# What scripts/sanitize.sh builds and runs: the host tests only (label "host"). Under ASan + UBSan
# (-O1) they run about ten times slower; the long physics validations (each over ~6 s in the
# Release build) are labelled "long" as well, which the sanitizer job of scripts/test.sh leaves out
# and `scripts/sanitize.sh --all` runs.
add_custom_target(host_tests DEPENDS ${_host_tests})
foreach(_t test_mesh_objects test_coupling_grid_exchange test_coupling_rigid_sph test_background_collider
           test_mpm_mixed_materials test_checkpoint_resume test_mpm_metal_snow test_coupling_rigid_mpm
           test_mpm_column_collapse test_mpm_fluid test_shipped_scenes test_web_view test_splat_objects
           test_sph_hydrostatic test_sdf_bake test_fill test_xpbd_soft_body test_coupling_rigid_xpbd)
  if(TEST ${_t})
    set_tests_properties(${_t} PROPERTIES LABELS "host;long")
  endif()
endforeach()

# Interop with an independent reader (tests/host/test_splat_transform_interop.cpp): the
# splat-transform CLI that scripts/splat_transform_check.sh installs (scripts/test.sh runs it).
if(NOT DEFINED SPLATSIM_SPLAT_TRANSFORM)
  if(DEFINED ENV{SPLATSIM_DEPS})
    set(SPLATSIM_SPLAT_TRANSFORM "$ENV{SPLATSIM_DEPS}/npm/splat-transform/node_modules/.bin/splat-transform")
  else()
    set(SPLATSIM_SPLAT_TRANSFORM "$ENV{HOME}/.cache/splatsim/npm/splat-transform/node_modules/.bin/splat-transform")
  endif()
endif()
if(TEST test_splat_transform_interop)
  set_tests_properties(test_splat_transform_interop PROPERTIES TIMEOUT 600 ENVIRONMENT
    "OMP_NUM_THREADS=2;OMP_PROC_BIND=false;SPLATSIM_SPLAT_TRANSFORM=${SPLATSIM_SPLAT_TRANSFORM}")
endif()

# MuJoCo 2.2.2 (Debian libmujoco-dev) is the reference for the rigid-body tests; linked to those only.
foreach(_t test_rigid_mujoco test_rigid_urdf test_rigid_integrators test_rigid_shapes test_rigid_limits)
  if(TARGET ${_t})
    find_path(SPLATSIM_MUJOCO_INCLUDE mujoco/mujoco.h REQUIRED)
    find_library(SPLATSIM_MUJOCO_LIB mujoco REQUIRED)
    target_include_directories(${_t} PRIVATE ${SPLATSIM_MUJOCO_INCLUDE})
    target_link_libraries(${_t} PRIVATE ${SPLATSIM_MUJOCO_LIB})
  endif()
endforeach()

# Every figure in docs/ is what its CSV draws now (scripts/plot_docs.py --check with Debian's
# python3-matplotlib, which scripts/setup.sh installs): a CSV changed without its PNG, a CSV
# without a figure or a figure no page shows fails.
add_test(NAME docs_plots COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/plot_docs.py --check
         --docs ${PROJECT_SOURCE_DIR}/docs)
set_tests_properties(docs_plots PROPERTIES TIMEOUT 300)
