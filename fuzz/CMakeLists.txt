# libFuzzer target for the 3DGS .ply reader: a project of its own (clang, sanitizers, no
# Kokkos), configured, built and run by scripts/fuzz.sh; the engine's build does not include it.
cmake_minimum_required(VERSION 3.21)
project(splatsim_fuzz LANGUAGES CXX)

if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "the fuzz target needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++-14")
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)

set(_root ${CMAKE_CURRENT_SOURCE_DIR}/..)
# Only what the reader needs.
add_executable(ply_reader_fuzz ply_reader_fuzz.cpp
  ${_root}/src/io/ply_gaussians.cpp ${_root}/src/io/gaussian_cloud.cpp)
target_include_directories(ply_reader_fuzz PRIVATE ${_root}/src)
set(_san -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all)
target_compile_options(ply_reader_fuzz PRIVATE ${_san} -O1 -g -fno-omit-frame-pointer)
target_link_options(ply_reader_fuzz PRIVATE ${_san})
