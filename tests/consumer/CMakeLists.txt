# A project outside the svdag tree that uses the installed package, as a user
# would: cmake -S tests/consumer -B <dir> -DCMAKE_PREFIX_PATH=<install prefix>
#   -DSVDAG_CONSUMER_COMPONENTS="vox;mesh;openvdb;gpu;sg"  components it requires
#       and builds a program against (svdag_consumer_<component>);
#   -DSVDAG_CONSUMER_ABSENT="mesh;..."  components it asks for as optional and
#       expects to be reported as not found (they were not built).
# svdag_consumer uses libsvdag alone.
cmake_minimum_required(VERSION 3.20)
project(svdag_consumer LANGUAGES C)

set(SVDAG_CONSUMER_COMPONENTS "" CACHE STRING "svdag components to require and use")
set(SVDAG_CONSUMER_ABSENT "" CACHE STRING "svdag components expected to be absent")
# The programs are C; the converters of meshes, OpenVDB grids and light
# fields are C++ libraries, which a project links as C++ (libsvdag, the .vox
# importer and the GPU runner need no C++).
foreach(component mesh openvdb sg)
  if(component IN_LIST SVDAG_CONSUMER_COMPONENTS)
    enable_language(CXX)
    break()
  endif()
endforeach()

find_package(svdag 1.0 CONFIG REQUIRED
  COMPONENTS ${SVDAG_CONSUMER_COMPONENTS}
  OPTIONAL_COMPONENTS ${SVDAG_CONSUMER_ABSENT})
foreach(component IN LISTS SVDAG_CONSUMER_ABSENT)
  if(svdag_${component}_FOUND OR TARGET svdag::${component})
    message(FATAL_ERROR "svdag component ${component} was found, but it was not built")
  endif()
endforeach()

function(consumer_program name source)
  add_executable(${name} ${source})
  set_target_properties(${name} PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON)
  target_compile_options(${name} PRIVATE -Wall -Wextra -Werror)
  target_link_libraries(${name} PRIVATE ${ARGN})
endfunction()

consumer_program(svdag_consumer main.c svdag::svdag)
foreach(component IN LISTS SVDAG_CONSUMER_COMPONENTS)
  # The component's target brings libsvdag and everything it links.
  consumer_program(svdag_consumer_${component} ${component}.c svdag::${component})
endforeach()
