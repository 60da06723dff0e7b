# Every fuzz/fuzz_<name>.c or .cpp is a libFuzzer target linked against
# libsvdag (and, for the importers, their library) and registered as a ctest
# test that fuzzes for SVDAG_FUZZ_SECONDS. fuzz/README.md describes them
# and records the long campaigns.
#
# Seeds: fuzz/corpus/fuzz_<name>/ (if present) is replayed first and never
# written to; what the fuzzer discovers goes into the build folder. Inputs in
# fuzz/regressions/fuzz_<name>/ (if present) are replayed by a separate test
# that must always pass.
file(GLOB svdag_fuzz_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.c
     ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)

# The C++ targets need clang++ (libFuzzer) and their converter's library.
set(svdag_fuzz_cxx OFF)
if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  set(svdag_fuzz_cxx ON)
else()
  message(STATUS "fuzz: the C++ compiler is not clang; the C++ targets are left out (use -DCMAKE_CXX_COMPILER=clang++-14)")
endif()

set(svdag_fuzz_flags -fsanitize=fuzzer,address,undefined)
foreach(source IN LISTS svdag_fuzz_sources)
  get_filename_component(name ${source} NAME_WE)
  get_filename_component(extension ${source} EXT)
  # Which library a target exercises, from its name.
  set(libraries svdag::svdag)
  set(options)
  set(no_leaks OFF)
  if(name MATCHES "^fuzz_mesh")
    if(NOT TARGET svdag_mesh)
      message(STATUS "fuzz: ${name} needs svdag_mesh (SVDAG_BUILD_MESH); left out")
      continue()
    endif()
    list(APPEND libraries svdag_mesh)
    if(name STREQUAL "fuzz_mesh_assimp")
      # Assimp 5.2 leaks inside its OBJ and STL readers on damaged input
      # (allocations of libassimp, freed by nobody): not ours to fix.
      set(no_leaks ON)
    endif()
  elseif(name MATCHES "^fuzz_(nanovdb|openvdb)")
    if(NOT TARGET svdag_openvdb)
      message(STATUS "fuzz: ${name} needs svdag_openvdb (SVDAG_BUILD_OPENVDB); left out")
      continue()
    endif()
    list(APPEND libraries svdag_openvdb)
    if(name STREQUAL "fuzz_openvdb")
      list(APPEND libraries OpenVDB::openvdb)
    endif()
  endif()
  if(extension STREQUAL ".cpp" AND NOT svdag_fuzz_cxx)
    continue()
  endif()
  add_executable(${name} ${source})
  if(extension STREQUAL ".cpp")
    target_compile_options(${name} PRIVATE ${SVDAG_CXX_WARNINGS} ${svdag_fuzz_flags})
  else()
    target_compile_options(${name} PRIVATE ${SVDAG_WARNINGS} ${svdag_fuzz_flags})
  endif()
  target_link_options(${name} PRIVATE ${svdag_fuzz_flags})
  target_link_libraries(${name} PRIVATE ${libraries})
  foreach(helper IN ITEMS svdag_vox)
    if(TARGET ${helper})
      target_link_libraries(${name} PRIVATE ${helper})
    endif()
  endforeach()

  set(work_corpus ${CMAKE_CURRENT_BINARY_DIR}/corpus/${name})
  set(artifacts ${CMAKE_CURRENT_BINARY_DIR}/artifacts)
  file(MAKE_DIRECTORY ${work_corpus} ${artifacts})
  set(args -max_total_time=${SVDAG_FUZZ_SECONDS} -timeout=10 -rss_limit_mb=2048 ${options}
      -artifact_prefix=${artifacts}/${name}-)
  if(name MATCHES "^fuzz_(mesh|nanovdb|openvdb)")
    list(APPEND args -max_len=65536)
  endif()
  list(APPEND args ${work_corpus})
  if(IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
    list(APPEND args ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  endif()
  # The streaming target reads whole files: it shares the reader's seeds.
  if(name STREQUAL "fuzz_stream")
    list(APPEND args ${CMAKE_CURRENT_SOURCE_DIR}/corpus/fuzz_reader)
  endif()
  # The .vox target seeds from the real files beside the repository (never
  # copied into it); libFuzzer only reads seed folders after the first.
  if(name STREQUAL "fuzz_vox" AND IS_DIRECTORY ${PROJECT_SOURCE_DIR}/../shared/data/vox)
    list(APPEND args -max_len=65536 ${PROJECT_SOURCE_DIR}/../shared/data/vox)
  endif()
  if(name STREQUAL "fuzz_nanovdb" AND IS_DIRECTORY ${PROJECT_SOURCE_DIR}/../shared/data/vdb)
    list(APPEND args ${PROJECT_SOURCE_DIR}/../shared/data/vdb) # its .nvdb files
  endif()
  if(no_leaks)
    list(APPEND options -detect_leaks=0)
    list(APPEND args -detect_leaks=0)
  endif()
  # fuzz.<target without fuzz_>, and .regressions (tests/README.md)
  string(REGEX REPLACE "^fuzz_" "fuzz." test ${name})
  add_test(NAME ${test} COMMAND ${name} ${args})
  math(EXPR test_timeout "${SVDAG_FUZZ_SECONDS} + 120")
  set_tests_properties(${test} PROPERTIES LABELS fuzz TIMEOUT ${test_timeout})
  if(no_leaks) # and none at exit either
    set_tests_properties(${test} PROPERTIES ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0:abort_on_error=1")
  endif()

  set(regressions ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
  if(IS_DIRECTORY ${regressions})
    # -runs=0 executes the given inputs once and stops.
    add_test(NAME ${test}.regressions COMMAND ${name} -runs=0 -timeout=10 ${options} ${regressions})
    set_tests_properties(${test}.regressions PROPERTIES LABELS fuzz TIMEOUT 300)
    if(no_leaks)
      set_tests_properties(${test}.regressions PROPERTIES ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0:abort_on_error=1")
    endif()
  endif()
endforeach()

if(NOT svdag_fuzz_sources)
  message(WARNING "SVDAG_BUILD_FUZZ is on but fuzz/ has no fuzz_*.c targets")
endif()
