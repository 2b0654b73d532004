cmake_minimum_required(VERSION 3.20)
project(glint VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(GLINT_WERROR "Treat warnings as errors (CI turns this on)" OFF)
option(GLINT_BUILD_TESTS "Build the GoogleTest suite" ON)
option(GLINT_BUILD_BENCH "Build the benchmarks" ON)

# Warnings live on an INTERFACE target every glint target links (pbrt's pbrt_warnings).
add_library(glint_warnings INTERFACE)
target_compile_options(glint_warnings INTERFACE -Wall -Wextra -Wpedantic)
# GCC 12 reports false -Wrestrict positives inside libstdc++ for "literal" + std::string&&
# at -O2 (GCC bug 105651); they are not in our code.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(glint_warnings INTERFACE -Wno-restrict)
endif()
if(GLINT_WERROR)
  target_compile_options(glint_warnings INTERFACE -Werror)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(tomlplusplus REQUIRED)
find_package(assimp REQUIRED)
find_package(embree 3 REQUIRED)
find_package(TBB REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
find_path(PCG_INCLUDE_DIR pcg_random.hpp REQUIRED)

# Where the fetched assets live (scripts/fetch-assets.sh); GLINT_ASSETS overrides at run time.
set(GLINT_ASSET_DIR "${PROJECT_SOURCE_DIR}/assets" CACHE PATH "Folder of fetched assets")

add_subdirectory(optics)
add_subdirectory(scenes)
add_subdirectory(raytrace)
add_subdirectory(localizer)
add_subdirectory(render)
add_subdirectory(app)

if(GLINT_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(GLINT_BUILD_BENCH)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(bench)
  endif()
endif()
