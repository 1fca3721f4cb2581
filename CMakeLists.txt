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
# CI's cross build: only modules/ (the DDS-free algorithm libraries) and their unit tests.
option(APACE_MODULES_ONLY "Build only modules/ and their unit tests" OFF)

list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(ApaceTargets)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(NLopt REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(Threads REQUIRED)
# Renderer (hil/) and visual odometry (modules/vio); both are skipped when OpenCV is missing.
find_package(OpenCV 4 QUIET COMPONENTS core imgproc video calib3d features2d imgcodecs)
if(NOT OpenCV_FOUND)
  message(STATUS "OpenCV not found: modules/vio, hil/ and apace-eval are not built (scripts/install-deps)")
endif()
# The VO's sliding-window bundle adjustment (modules/vio).
find_package(Ceres 2.1 QUIET)
# Debian's Ceres package names LAPACK/BLAS by absolute path (/usr/lib/<triple>/liblapack.so);
# under a cross toolchain that path is the host's, so it is moved into the sysroot.
if(Ceres_FOUND AND CMAKE_CROSSCOMPILING AND APACE_SYSROOT)
  get_target_property(_apace_ceres_libs Ceres::ceres INTERFACE_LINK_LIBRARIES)
  list(TRANSFORM _apace_ceres_libs REPLACE "^/usr/" "${APACE_SYSROOT}/usr/")
  set_target_properties(Ceres::ceres PROPERTIES INTERFACE_LINK_LIBRARIES "${_apace_ceres_libs}")
endif()
if(OpenCV_FOUND AND NOT Ceres_FOUND)
  message(STATUS "Ceres not found: modules/vio, hil/ and apace-eval are not built (scripts/install-deps)")
endif()

if(APACE_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  # Eigen's own heap check, which the allocation guard switches (tests/support/alloc_guard.hpp).
  # Everywhere, or inline Eigen code would differ between translation units; it asserts only
  # where asserts are on (Debug: the sanitizer presets) and is compiled out under NDEBUG.
  add_compile_definitions(EIGEN_RUNTIME_NO_MALLOC)
endif()
if(APACE_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()

add_subdirectory(modules)
if(NOT APACE_MODULES_ONLY)
  add_subdirectory(rt)
  add_subdirectory(rt/tracing)
  add_subdirectory(drivers)
  add_subdirectory(hil)
  add_subdirectory(apps)
endif()
if(APACE_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(APACE_BUILD_BENCH AND NOT APACE_MODULES_ONLY)
  add_subdirectory(bench)
endif()
if(NOT APACE_MODULES_ONLY)
  include(ApacePackaging)
  apace_install_programs(apace-plan apace-profile apace-worlds apace-suite apace-eval apace-can apace-vio apace-planner apace-setpoint
    apace-goal apace-launch apace-latency apace-bench apace-record apace-log apace-replay)
  apace_configure_deb_depends()
endif()
