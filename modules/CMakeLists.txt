# Pure algorithm libraries, in dependency order. None of them may include DDS, socket or
# process headers (see modules/README.md).
set(APACE_MODULES core optim bspline map features visibility scenario frontend position_opt perception_cost yaw planner guidance validation worlds vio)
foreach(m ${APACE_MODULES})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${m}/CMakeLists.txt)
    add_subdirectory(${m})
  endif()
endforeach()
