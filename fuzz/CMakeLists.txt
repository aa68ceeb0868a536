# libFuzzer targets (added by the top CMakeLists.txt when SPLATSIM_BUILD_FUZZ is on: the sanitize
# preset, clang, the whole engine built with -fsanitize=address,undefined,fuzzer-no-link). Each
# links the engine library and -fsanitize=fuzzer (libFuzzer's main); scripts/fuzz.sh seeds and
# runs them for a bounded time.
set(SPLATSIM_FUZZ_TARGETS ply_reader_fuzz scene_parser_fuzz urdf_loader_fuzz mjcf_loader_fuzz mesh_loader_fuzz)
foreach(_t ${SPLATSIM_FUZZ_TARGETS})
  add_executable(${_t} ${_t}.cpp)
  target_link_libraries(${_t} PRIVATE splatsim_core)
  target_include_directories(${_t} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_options(${_t} PRIVATE -fsanitize=fuzzer)
endforeach()
add_custom_target(fuzz_targets DEPENDS ${SPLATSIM_FUZZ_TARGETS})
