# Every fuzz/fuzz_<name>.c is a libFuzzer target linked against libsvdag and
# registered as a ctest test that fuzzes for SVDAG_FUZZ_SECONDS.
#
# Seeds: fuzz/corpus/fuzz_<name>/ (if present) is replayed first and never
# written to; what the fuzzer discovers goes into the build folder. Inputs in
# fuzz/regressions/fuzz_<name>/ (if present) are replayed by a separate test
# that must always pass.
file(GLOB svdag_fuzz_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.c)

set(svdag_fuzz_flags -fsanitize=fuzzer,address,undefined)
foreach(source IN LISTS svdag_fuzz_sources)
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_compile_options(${name} PRIVATE ${SVDAG_WARNINGS} ${svdag_fuzz_flags})
  target_link_options(${name} PRIVATE ${svdag_fuzz_flags})
  target_link_libraries(${name} PRIVATE svdag::svdag)
  foreach(helper IN ITEMS svdag_vox)
    if(TARGET ${helper})
      target_link_libraries(${name} PRIVATE ${helper})
    endif()
  endforeach()

  set(work_corpus ${CMAKE_CURRENT_BINARY_DIR}/corpus/${name})
  set(artifacts ${CMAKE_CURRENT_BINARY_DIR}/artifacts)
  file(MAKE_DIRECTORY ${work_corpus} ${artifacts})
  set(args -max_total_time=${SVDAG_FUZZ_SECONDS} -timeout=10 -rss_limit_mb=2048
      -artifact_prefix=${artifacts}/${name}- ${work_corpus})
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
  add_test(NAME ${name} COMMAND ${name} ${args})
  math(EXPR test_timeout "${SVDAG_FUZZ_SECONDS} + 120")
  set_tests_properties(${name} PROPERTIES LABELS fuzz TIMEOUT ${test_timeout})

  set(regressions ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
  if(IS_DIRECTORY ${regressions})
    # -runs=0 executes the given inputs once and stops.
    add_test(NAME ${name}_regressions COMMAND ${name} -runs=0 -timeout=10 ${regressions})
    set_tests_properties(${name}_regressions PROPERTIES LABELS fuzz TIMEOUT 300)
  endif()
endforeach()

if(NOT svdag_fuzz_sources)
  message(WARNING "SVDAG_BUILD_FUZZ is on but fuzz/ has no fuzz_*.c targets")
endif()
