# Host code: everything in src/ but the CLI entry point is the engine library.
file(GLOB_RECURSE SPLATSIM_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp
     ${PROJECT_SOURCE_DIR}/backends/embree/*.cpp)
list(FILTER SPLATSIM_CORE_SOURCES EXCLUDE REGEX ".*/cli/main\\.cpp$")
add_library(splatsim_core STATIC ${SPLATSIM_CORE_SOURCES})
find_package(tinyxml2 CONFIG REQUIRED)  # src/rigid/mjcf_loader.cpp
target_link_libraries(splatsim_core PRIVATE tinyxml2::tinyxml2)
target_include_directories(splatsim_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(splatsim_core PUBLIC splatsim_kernels Eigen3::Eigen hdf5::hdf5
                      PkgConfig::TOMLPP nlohmann_json::nlohmann_json embree assimp::assimp)
target_compile_definitions(splatsim_core PUBLIC SPLATSIM_VERSION="${PROJECT_VERSION}")

add_executable(splatsim cli/main.cpp)
target_link_libraries(splatsim PRIVATE splatsim_core CLI11::CLI11)
# URDF (src/rigid/urdf_loader.cpp): Debian's liburdfdom-dev, CMake config urdfdom.
find_package(urdfdom CONFIG REQUIRED)
target_link_libraries(splatsim_core PRIVATE urdfdom::urdfdom_model)
