# ctest toolchain_sysroot_check (label unit): toolchain/aarch64-linux-gnu.cmake against fake
# sysroots, without network or a real sysroot; a few seconds.
#   cmake -DSOURCE_DIR=<repo> -DWORK_DIR=<scratch> -P tests/cross/check_toolchain.cmake
# Exit 77 (skipped) after the missing-sysroot checks when the cross compiler is not installed.
cmake_minimum_required(VERSION 3.25)
set(toolchain "${SOURCE_DIR}/toolchain/aarch64-linux-gnu.cmake")
set(probe "${SOURCE_DIR}/tests/cross")
file(REMOVE_RECURSE "${WORK_DIR}")
file(MAKE_DIRECTORY "${WORK_DIR}")
set(failures 0)

function(fail what)
  message(SEND_ERROR "FAIL: ${what}")
  math(EXPR n "${failures} + 1")
  set(failures ${n} PARENT_SCOPE)
endfunction()

# configure(<name> <result-var> <output-var> [cmake args...])
function(configure name rc_var out_var)
  execute_process(COMMAND "${CMAKE_COMMAND}" -S "${probe}" -B "${WORK_DIR}/${name}"
      -G Ninja --toolchain "${toolchain}" ${ARGN}
    RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 30)
  set(${rc_var} "${rc}" PARENT_SCOPE)
  # CMake wraps messages at spaces: compare with all whitespace runs made one space.
  string(REGEX REPLACE "[ \t\n]+" " " all "${out}${err}")
  set(${out_var} "${all}" PARENT_SCOPE)
endfunction()

# expect(<text> <output> <what>): literal substring check
function(expect text output what)
  string(FIND "${output}" "${text}" at)
  if(at EQUAL -1)
    fail("${what}: no '${text}' in:\n${output}")
    set(failures ${failures} PARENT_SCOPE)
  endif()
endfunction()

# 1. Missing sysroot: configure fails and says how to get one.
configure(missing rc out -DAPACE_SYSROOT=${WORK_DIR}/no-such-sysroot)
if(rc EQUAL 0)
  fail("configure with a missing sysroot succeeded")
endif()
expect("APACE_SYSROOT='${WORK_DIR}/no-such-sysroot' is not an aarch64-linux-gnu sysroot" "${out}" "missing sysroot")
expect("scripts/install-deps --cross arm64" "${out}" "missing sysroot hint")

# 2. An empty folder is not a sysroot either.
file(MAKE_DIRECTORY "${WORK_DIR}/empty")
configure(empty rc out -DAPACE_SYSROOT=${WORK_DIR}/empty)
if(rc EQUAL 0)
  fail("configure with an empty sysroot succeeded")
endif()

find_program(cross_cxx aarch64-linux-gnu-g++)
find_program(cross_cc aarch64-linux-gnu-gcc)
find_program(qemu_exe qemu-aarch64)
find_program(timeout_exe timeout)
if(NOT cross_cxx OR NOT cross_cc OR NOT qemu_exe OR NOT timeout_exe)
  if(failures GREATER 0)
    message(FATAL_ERROR "${failures} check(s) failed")
  endif()
  message(STATUS "aarch64-linux-gnu-gcc/g++ or qemu-aarch64 not installed: sysroot layouts not checked (skipped)")
  return()  # skipped: ctest matches the message above (cmake_language(EXIT) needs CMake 3.29; bookworm has 3.25)
endif()

# 3. Debian layout (lib/ and usr/lib/ separate), as scripts/install-deps makes it.
set(debian "${WORK_DIR}/fake sysroot debian")   # a space on purpose
file(WRITE "${debian}/usr/include/stdio.h" "")
file(WRITE "${debian}/lib/aarch64-linux-gnu/libc.so.6" "")
configure(debian rc out "-DAPACE_SYSROOT=${debian}")
if(NOT rc EQUAL 0)
  fail("configure with the Debian-layout fake sysroot failed:\n${out}")
endif()
expect("APACE_PROBE crosscompiling=[TRUE]" "${out}" "debian")
expect("APACE_PROBE sysroot=[${debian}]" "${out}" "debian sysroot")
string(REGEX MATCH "APACE_PROBE emulator=\\[([^]]*)\\]" emu "${out}")
if(NOT CMAKE_MATCH_1 STREQUAL "${timeout_exe};-s;KILL;900;${qemu_exe};-L;${debian}")
  fail("emulator is not 'timeout -s KILL <s> qemu-aarch64 -L <sysroot>': ${emu}")
endif()
expect("APACE_PROBE find_root_path=[${debian}]" "${out}" "debian find root")
expect("APACE_PROBE modes=[NEVER,ONLY,ONLY,ONLY]" "${out}" "find modes")
expect("-isystem ${debian}/usr/include" "${out}" "sysroot include in flags")
string(REGEX MATCH "APACE_PROBE cxx_flags_init=\\[[^]]*\\]" flags "${out}")
if(flags MATCHES "-isystem /usr/aarch64-linux-gnu/include[] ]")
  fail("the toolchain's own glibc headers are on the include path: ${flags}")
endif()

# 4. Merged-/usr layout (JetPack 6 / Ubuntu 22.04: lib -> usr/lib) and APACE_TARGET_CPU.
set(jetpack "${WORK_DIR}/jetpack")
file(WRITE "${jetpack}/usr/include/stdio.h" "")
file(WRITE "${jetpack}/usr/lib/aarch64-linux-gnu/libc.so.6" "")
file(CREATE_LINK usr/lib "${jetpack}/lib" SYMBOLIC)
configure(jetpack rc out -DAPACE_SYSROOT=${jetpack} -DAPACE_TARGET_CPU=cortex-a78ae)
if(NOT rc EQUAL 0)
  fail("configure with the merged-usr fake sysroot failed:\n${out}")
endif()
expect("APACE_PROBE sysroot=[${jetpack}]" "${out}" "jetpack sysroot")
expect("-mcpu=cortex-a78ae" "${out}" "APACE_TARGET_CPU")

# 5. No APACE_SYSROOT: the default is <source>/.sysroot/arm64 (accepted or reported missing).
configure(default rc out)
get_filename_component(default_sysroot "${SOURCE_DIR}/.sysroot/arm64" ABSOLUTE)
expect("${default_sysroot}" "${out}" "default sysroot")

if(failures GREATER 0)
  message(FATAL_ERROR "${failures} check(s) failed")
endif()
message(STATUS "toolchain sysroot checks passed")
