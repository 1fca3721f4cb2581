cmake_minimum_required(VERSION 3.25)
project(apace VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

# Every executable of the project lands in <build>/bin.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)

option(APACE_BUILD_TESTS "Build the GoogleTest suite" ON)
option(APACE_BUILD_BENCH "Build the Google Benchmark executables" ON)
option(APACE_WERROR "Treat warnings as errors" OFF)

list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(ApaceTargets)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(NLopt REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(Threads REQUIRED)

if(APACE_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()
if(APACE_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()

add_subdirectory(modules)
add_subdirectory(rt)
add_subdirectory(apps)
if(APACE_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(APACE_BUILD_BENCH)
  add_subdirectory(bench)
endif()
