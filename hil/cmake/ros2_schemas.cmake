# Generates the ros2msg schemas of the MCAP logs from rt/msg/ros2/*.msg (run at build time):
#   cmake -DMSG_DIR=<dir of .msg files> -DOUT=<file.cpp> -P ros2_schemas.cmake
# A schema is the type's .msg text followed, for every apace_msgs type it uses (transitively,
# first use first), by a line of 80 '=', "MSG: apace_msgs/<Type>" and that type's text: the
# layout ROS 2's rosbag2 MCAP storage writes and Foxglove / the MCAP tools parse.
cmake_minimum_required(VERSION 3.20)
file(GLOB msg_files "${MSG_DIR}/*.msg")
list(SORT msg_files)
set(names)
foreach(f ${msg_files})
  get_filename_component(n "${f}" NAME_WE)
  file(READ "${f}" text)
  set(text_${n} "${text}")
  list(APPEND names ${n})
endforeach()

# Types a .msg text uses in field declarations (comment lines never start with a type).
function(direct_deps name out)
  string(REGEX MATCHALL "\n[ \t]*apace_msgs/[A-Za-z0-9_]+" hits "\n${text_${name}}")
  set(deps)
  foreach(h ${hits})
    string(REGEX REPLACE ".*apace_msgs/" "" t "${h}")
    if(NOT DEFINED text_${t})
      message(FATAL_ERROR "${name}.msg uses apace_msgs/${t}, but ${t}.msg is not in ${MSG_DIR}")
    endif()
    list(APPEND deps ${t})
  endforeach()
  list(REMOVE_DUPLICATES deps)
  set(${out} ${deps} PARENT_SCOPE)
endfunction()

string(REPEAT "=" 80 rule)
set(body "")
foreach(n ${names})
  set(done ${n})
  direct_deps(${n} queue)
  set(order)
  while(queue)
    list(POP_FRONT queue t)
    if(t IN_LIST done)
      continue()
    endif()
    list(APPEND done ${t})
    list(APPEND order ${t})
    direct_deps(${t} more)
    list(APPEND queue ${more})
  endwhile()
  set(schema "${text_${n}}")
  foreach(t ${order})
    set(schema "${schema}${rule}\nMSG: apace_msgs/${t}\n${text_${t}}")
  endforeach()
  string(FIND "${schema}" ")apace_msg\"" clash)
  if(NOT clash EQUAL -1)
    message(FATAL_ERROR "${n}.msg contains the raw-string delimiter")
  endif()
  string(APPEND body "    {\"${n}\", R\"apace_msg(${schema})apace_msg\"},\n")
endforeach()

set(content "// Generated from rt/msg/ros2/*.msg by hil/cmake/ros2_schemas.cmake at build time: do not edit.
#include \"apace/hil/ros2_schemas.hpp\"

namespace apace::hil {
namespace {
constexpr Ros2Schema kSchemas[] = {
${body}};
}  // namespace

std::span<const Ros2Schema> ros2_schemas() noexcept { return kSchemas; }

}  // namespace apace::hil
")
# Rewrite only on change (no needless rebuilds).
if(EXISTS "${OUT}")
  file(READ "${OUT}" old)
  if(old STREQUAL content)
    return()
  endif()
endif()
file(WRITE "${OUT}" "${content}")
