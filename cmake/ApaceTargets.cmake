# Helpers shared by every folder: one place for warnings, libraries and tests.

function(apace_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
    -Wno-sign-conversion $<$<BOOL:${APACE_WERROR}>:-Werror>)
endfunction()

# apace_library(NAME SOURCES ... DEPS ...): a static library apace_NAME with include/ public.
function(apace_library name)
  cmake_parse_arguments(A "" "" "SOURCES;DEPS" ${ARGN})
  add_library(apace_${name} STATIC ${A_SOURCES})
  add_library(apace::${name} ALIAS apace_${name})
  target_include_directories(apace_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(apace_${name} PUBLIC ${A_DEPS})
  apace_warnings(apace_${name})
endfunction()

# apace_executable(NAME SOURCES ... DEPS ... [WITH_SOURCE_DIR]): an executable in <build>/bin
# linking DEPS privately; WITH_SOURCE_DIR defines APACE_SOURCE_DIR (the checkout, for shipped
# configs and scenarios).
function(apace_executable name)
  cmake_parse_arguments(A "WITH_SOURCE_DIR" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${A_SOURCES})
  target_link_libraries(${name} PRIVATE ${A_DEPS})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
  if(A_WITH_SOURCE_DIR)
    target_compile_definitions(${name} PRIVATE APACE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  endif()
  apace_warnings(${name})
endfunction()

# toolchain/aarch64-linux-gnu.cmake puts the sysroot's include path into CMAKE_<LANG>_FLAGS_INIT.
if(APACE_TOOLCHAIN_NOSTDINC AND NOT CMAKE_CXX_FLAGS MATCHES "-nostdinc")
  message(FATAL_ERROR "CMAKE_CXX_FLAGS='${CMAKE_CXX_FLAGS}' replaced the cross toolchain's include "
    "flags: drop -DCMAKE_CXX_FLAGS (use APACE_TARGET_CPU, CMAKE_CXX_FLAGS_RELEASE or CXXFLAGS) and reconfigure "
    "in a fresh build folder")
endif()

# Prefix for tests that start project executables themselves (popen): the emulator on cross
# builds (as one shell-quoted string), empty on host builds. Compile definition APACE_TEST_LAUNCHER.
set(APACE_TEST_LAUNCHER "")
if(CMAKE_CROSSCOMPILING AND CMAKE_CROSSCOMPILING_EMULATOR)
  foreach(arg IN LISTS CMAKE_CROSSCOMPILING_EMULATOR)
    string(APPEND APACE_TEST_LAUNCHER "'${arg}' ")
  endforeach()
  set(APACE_EMULATED_TIMEOUT_SCALE 4 CACHE STRING "Test timeouts are multiplied by this under the emulator")
endif()
# The emulator alone (no `timeout` wrapper), for tests that start long-running project
# processes and stop them by PID: a SIGKILL to a `timeout` would leave its emulated child
# running. Compile definition APACE_TEST_EMULATOR; empty on host builds.
set(APACE_TEST_EMULATOR "")
if(CMAKE_CROSSCOMPILING AND APACE_QEMU)
  set(APACE_TEST_EMULATOR "'${APACE_QEMU}' '-L' '${CMAKE_SYSROOT}' ")
endif()

# Sanitizer builds (APACE_SANITIZER, set by the asan / tsan presets) instrument every memory
# access: the rt processes start and plan several times slower (tests/README.md has the
# figures). Every ctest TIMEOUT, and the waits of tests that start processes
# (tests/rt_process_harness.hpp: scaled()), are multiplied by this one factor (compile
# definition APACE_TEST_TIME_SCALE; 1 without a sanitizer). Tests of deadlines and rates carry
# the label timing and are not built under sanitizers at all.
set(APACE_SANITIZER_TIME_SCALE 4 CACHE STRING "Test waits and timeouts are multiplied by this under a sanitizer")
set(APACE_TEST_TIME_SCALE 1)
if(APACE_SANITIZER)
  set(APACE_TEST_TIME_SCALE ${APACE_SANITIZER_TIME_SCALE})
endif()

# apace_test(NAME SOURCES ... DEPS ... [LABELS ...] [TIMEOUT s] [RESOURCE_LOCK name]): a GoogleTest
# executable; each case is a ctest test. RESOURCE_LOCK serializes its cases with every other test
# holding the same lock (e.g. "roudi": one iceoryx RouDi per machine).
function(apace_test name)
  if(NOT APACE_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(A "RUN_SERIAL" "TIMEOUT;RESOURCE_LOCK" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${A_SOURCES})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
  target_link_libraries(${name} PRIVATE ${A_DEPS} GTest::gtest GTest::gmock GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(${name} PRIVATE APACE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    APACE_BINARY_DIR="${PROJECT_BINARY_DIR}" APACE_TEST_LAUNCHER="${APACE_TEST_LAUNCHER}"
    APACE_TEST_EMULATOR="${APACE_TEST_EMULATOR}" APACE_TEST_TIME_SCALE=${APACE_TEST_TIME_SCALE})
  apace_warnings(${name})
  if(NOT A_TIMEOUT)
    set(A_TIMEOUT 300)
  endif()
  # One label per executable: "unit" unless it names its own (timing, integration, hil).
  # (gtest_discover_tests cannot pass a list-valued property through its generated script.)
  set(labels unit)
  if(A_LABELS)
    set(labels ${A_LABELS})
  endif()
  # Cross builds: discovery and every case run through CMAKE_CROSSCOMPILING_EMULATOR (the
  # target's CROSSCOMPILING_EMULATOR); qemu is slower, so discovery and cases get more time.
  set(discovery_timeout 5)
  if(CMAKE_CROSSCOMPILING_EMULATOR)
    set(discovery_timeout 120)
    math(EXPR A_TIMEOUT "${A_TIMEOUT} * ${APACE_EMULATED_TIMEOUT_SCALE}")
  endif()
  math(EXPR A_TIMEOUT "${A_TIMEOUT} * ${APACE_TEST_TIME_SCALE}")
  set(extra_properties)
  # TSan: the suppressions for Debian's uninstrumented Cyclone DDS / iceoryx (tests/tsan.supp)
  # for every ctest invocation, and inherited by the processes a test starts.
  if(APACE_SANITIZER STREQUAL "tsan")
    list(APPEND extra_properties ENVIRONMENT
      "TSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/tests/tsan.supp second_deadlock_stack=1")
  endif()
  if(A_RESOURCE_LOCK)
    list(APPEND extra_properties RESOURCE_LOCK ${A_RESOURCE_LOCK})
  endif()
  if(A_RUN_SERIAL)  # real-time runs that a parallel test would starve of CPU
    list(APPEND extra_properties RUN_SERIAL TRUE)
  endif()
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT ${discovery_timeout}
    PROPERTIES LABELS "${labels}" TIMEOUT ${A_TIMEOUT} ${extra_properties})
endfunction()

# The cross toolchain's configure path (APACE_SYSROOT, emulator, missing-sysroot error) against a
# fake sysroot: host builds only, seconds, no network. Registered at the end of the top-level
# CMakeLists (after enable_testing).
function(apace_toolchain_tests)
  if(NOT APACE_BUILD_TESTS)
    return()
  endif()
  if(CMAKE_CROSSCOMPILING)
    # The arm64 .deb (cpack with the computed Depends); needs the processes, so not in
    # modules-only builds. Host tools only: no emulator.
    if(TARGET apace-planner)
      add_test(NAME arm64_package
        COMMAND ${CMAKE_COMMAND} -DBINARY_DIR=${PROJECT_BINARY_DIR} -DWORK_DIR=${PROJECT_BINARY_DIR}/arm64_package_check
          -DCPACK=${CMAKE_CPACK_COMMAND} -DREADELF=${CMAKE_READELF} -P ${PROJECT_SOURCE_DIR}/tests/cross/check_arm64_package.cmake)
      set_tests_properties(arm64_package PROPERTIES LABELS integration TIMEOUT 300)
    endif()
    return()
  endif()
  add_test(NAME toolchain_sysroot_check
    COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
      -DWORK_DIR=${PROJECT_BINARY_DIR}/toolchain_sysroot_check -P ${PROJECT_SOURCE_DIR}/tests/cross/check_toolchain.cmake)
  set_tests_properties(toolchain_sysroot_check PROPERTIES LABELS unit TIMEOUT 60 SKIP_REGULAR_EXPRESSION "sysroot layouts not checked \\(skipped\\)")
endfunction()
cmake_language(DEFER DIRECTORY ${PROJECT_SOURCE_DIR} CALL apace_toolchain_tests)
