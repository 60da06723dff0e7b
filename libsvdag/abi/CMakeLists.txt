# A debug-info copy of libsvdag for the ABI check (tests/abi): libabigail's
# abidw reads the public types and functions from DWARF, and the shipped
# library has none. Types and layouts do not depend on the optimisation
# level, so the same sources built with -g describe the shipped ABI.
# Sanitizer and fuzz builds leave it out: the Release stage runs the check.
find_program(SVDAG_ABIDW abidw)
find_program(SVDAG_ABIDIFF abidiff)
if(NOT SVDAG_ABIDW OR NOT SVDAG_ABIDIFF)
  message(STATUS "abidw/abidiff not found (Debian: abigail-tools): the ABI check is skipped")
  return()
endif()
if(SVDAG_SANITIZE OR SVDAG_BUILD_FUZZ)
  return()
endif()

get_target_property(svdag_abi_sources svdag SOURCES)
get_target_property(svdag_abi_source_dir svdag SOURCE_DIR)
list(TRANSFORM svdag_abi_sources PREPEND "${svdag_abi_source_dir}/"
     REGEX "^[^/]")
add_library(svdag_abi_probe SHARED ${svdag_abi_sources})
get_target_property(svdag_abi_defines svdag COMPILE_DEFINITIONS)
target_compile_definitions(svdag_abi_probe PRIVATE ${svdag_abi_defines} SVDAG_SHARED)
target_include_directories(svdag_abi_probe PRIVATE ${svdag_abi_source_dir}/include)
target_compile_options(svdag_abi_probe PRIVATE -g -O1)
target_link_libraries(svdag_abi_probe PRIVATE PkgConfig::ZSTD Threads::Threads m)
set_target_properties(svdag_abi_probe PROPERTIES C_VISIBILITY_PRESET hidden
  OUTPUT_NAME svdag LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/probe
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
