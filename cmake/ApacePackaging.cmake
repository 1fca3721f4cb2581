# Install layout and Debian packages (CPack DEB), for the host (amd64) and the Orin (arm64).
#   cmake --build --preset default && (cd build && cpack)             -> apace_<ver>_amd64.deb
#   cmake --build --preset orin-release && (cd build-orin && cpack)   -> apace_<ver>_arm64.deb
# Layout under CMAKE_INSTALL_PREFIX (packages: /opt/apace): bin/ (the tools and processes),
# share/apace/ (plot scripts), share/apace/config/ (YAML, Cyclone and RouDi configs),
# share/apace/scenarios/, lib/systemd/system/ (units; the package links them into
# /lib/systemd/system in its postinst, see packaging/).
include(GNUInstallDirs)

# Executables the package ships; each subsystem adds its own with apace_install_programs().
function(apace_install_programs)
  foreach(t ${ARGN})
    if(TARGET ${t})
      install(TARGETS ${t} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT runtime)
      set_property(GLOBAL APPEND PROPERTY APACE_DEB_PROGRAMS "${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/${t}")
    endif()
  endforeach()
endfunction()

# Cross builds: writes the cpack-time script that computes the arm64 Depends (call it after
# the last apace_install_programs).
function(apace_configure_deb_depends)
  if(NOT CMAKE_CROSSCOMPILING)
    return()
  endif()
  get_property(APACE_DEB_PROGRAMS GLOBAL PROPERTY APACE_DEB_PROGRAMS)
  configure_file(${PROJECT_SOURCE_DIR}/cmake/ApaceDebDepends.cmake.in ${PROJECT_BINARY_DIR}/ApaceDebDepends.cmake @ONLY)
endfunction()

install(FILES ${PROJECT_SOURCE_DIR}/README.md ${PROJECT_SOURCE_DIR}/docs/PERFORMANCE.md
        DESTINATION ${CMAKE_INSTALL_DOCDIR} COMPONENT runtime)
install(FILES ${PROJECT_SOURCE_DIR}/scripts/plot_plan.py ${PROJECT_SOURCE_DIR}/scripts/plot_profile.py
  ${PROJECT_SOURCE_DIR}/scripts/plot_suite.py
        DESTINATION ${CMAKE_INSTALL_DATADIR}/apace COMPONENT runtime)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/config/ DESTINATION ${CMAKE_INSTALL_DATADIR}/apace/config
        COMPONENT runtime FILES_MATCHING PATTERN "*.yaml" PATTERN "*.xml" PATTERN "*.toml" PATTERN "README.md" EXCLUDE)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/scenarios/ DESTINATION ${CMAKE_INSTALL_DATADIR}/apace/scenarios
        COMPONENT runtime FILES_MATCHING PATTERN "*.yaml")

# systemd units for RouDi and the real-time processes, written at install time with the
# prefix actually used (cmake --install --prefix P, or /opt/apace in the package), so that a
# staged install can be checked with systemd-analyze verify.
function(apace_install_systemd_units)
  set(_dir ${PROJECT_SOURCE_DIR}/packaging/systemd)
  foreach(unit apace-roudi.service apace-vio.service apace-planner.service apace-setpoint.service apace.target)
    install(CODE "set(APACE_PREFIX \"\${CMAKE_INSTALL_PREFIX}\")
      configure_file(\"${_dir}/${unit}.in\" \"\$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/lib/systemd/system/${unit}\" @ONLY)
      message(STATUS \"Installing: \$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/lib/systemd/system/${unit}\")"
      COMPONENT runtime)
  endforeach()
  set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
      "${PROJECT_SOURCE_DIR}/packaging/debian/postinst;${PROJECT_SOURCE_DIR}/packaging/debian/prerm" PARENT_SCOPE)
  set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "iceoryx" PARENT_SCOPE)
endfunction()
if(TARGET apace-planner AND TARGET apace-setpoint AND TARGET apace-vio)
  apace_install_systemd_units()
endif()

set(CPACK_GENERATOR DEB)
set(CPACK_STRIP_FILES ON)  # RelWithDebInfo binaries are ~70 MB with their debug info
set(CPACK_PACKAGE_NAME apace)
set(CPACK_PACKAGE_VENDOR "apace project")
set(CPACK_PACKAGE_CONTACT "apace maintainers <maintainers@apace.invalid>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "Perception-aware trajectory planning for quadrotors (APACE)")
set(CPACK_PACKAGING_INSTALL_PREFIX /opt/apace)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
if(CMAKE_CROSSCOMPILING)
  # dpkg-shlibdeps cannot inspect foreign binaries without the target's dpkg database: the
  # Depends come from cmake/ApaceDebDepends.cmake.in at cpack time.
  set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE arm64)
  set(APACE_DEB_DEPENDS "" CACHE STRING
    "arm64 package Depends; empty: computed from the binaries and the sysroot's shlibs (JetPack roots: set it)")
  set(CPACK_PROJECT_CONFIG_FILE ${PROJECT_BINARY_DIR}/ApaceDebDepends.cmake)
else()
  execute_process(COMMAND dpkg --print-architecture OUTPUT_VARIABLE _apace_arch OUTPUT_STRIP_TRAILING_WHITESPACE
                  ERROR_QUIET)
  if(_apace_arch)
    set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE ${_apace_arch})
  endif()
  set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
endif()
include(CPack)
