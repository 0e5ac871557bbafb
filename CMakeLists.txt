cmake_minimum_required(VERSION 3.22)
project(hmr_fleet VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Online distributed task allocation for heterogeneous hospital robot fleets (HMR-ODTA)")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Executables land in one folder so scripts and tests find them without knowing the tree.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

include(CTest)  # defines BUILD_TESTING (ON by default)

# Every dependency is a Debian package; nothing is downloaded or vendored.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(octomap REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(YAMLCPP REQUIRED IMPORTED_TARGET yaml-cpp)
find_package(CycloneDDS REQUIRED)  # also brings idlc_generate (idl/)

# Shipped configs and maps; executables fall back to this folder when not given paths.
set(HMR_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/deploy" CACHE PATH "Folder holding config/ and maps/")

# AddressSanitizer and UndefinedBehaviorSanitizer over everything built here: the unit tier
# passes under them as it does without (docs/testing.md, "Sanitizers"). Any undefined behaviour
# stops the process, so a test cannot pass over one.
option(HMR_SANITIZE "Build with -fsanitize=address,undefined (docs/testing.md)" OFF)
if(HMR_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# libFuzzer targets (tests/fuzz): every library built for coverage and with the sanitizers, as
# libFuzzer needs; clang only. tests/fuzz/short_runs.sh configures a build of its own with it.
option(HMR_FUZZ "Build the libFuzzer targets of tests/fuzz (clang)" OFF)
if(HMR_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "HMR_FUZZ needs clang (CC=clang CXX=clang++): libFuzzer is clang's")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

function(hmr_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
  # GCC 12 reports false -Wrestrict warnings on "literal" + std::string (GCC bug 105651).
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    target_compile_options(${target} PRIVATE -Wno-restrict)
  endif()
endfunction()

add_subdirectory(idl)
add_subdirectory(common)
add_subdirectory(sim_world)
add_subdirectory(request_server)
add_subdirectory(robot_agent)
add_subdirectory(experiments)
add_subdirectory(deploy)

if(BUILD_TESTING)
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

add_subdirectory(tests/benchmarks)
# Test-only: the container image's build context leaves tests/ out (deploy/docker: .dockerignore).
if(BUILD_TESTING OR HMR_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
