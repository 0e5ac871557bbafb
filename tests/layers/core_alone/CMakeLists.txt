# The allocation core on its own, as tests/layers/core_builds_without_dds.sh builds it: only the
# packages the core declares, Cyclone DDS made unfindable and its headers shadowed by ones that
# fail to compile. If the core (or a header it includes) needed DDS, this would not build.
cmake_minimum_required(VERSION 3.22)
project(hmr_core_alone LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(HMR_SOURCE_DIR "" CACHE PATH "The hmr-fleet checkout")
set(HMR_POISON_DIR "" CACHE PATH "Headers named like Cyclone's that #error, searched before the system's")
include_directories(BEFORE SYSTEM ${HMR_POISON_DIR})

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(octomap REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(YAMLCPP REQUIRED IMPORTED_TARGET yaml-cpp)
function(hmr_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wno-restrict)
endfunction()
add_subdirectory(${HMR_SOURCE_DIR}/common/core core)

# A program on the core, to see what it links.
add_executable(core_user core_user.cpp)
target_link_libraries(core_user PRIVATE hmr::core)
