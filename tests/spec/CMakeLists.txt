# Tests that tie spec/svdag-format.md to the reference implementation:
#   test_worked_example  the byte dump of section 13 and the attribute-index
#                        example of section 7.4, rebuilt with the public API;
#   spec.rules           every MUST rule cited in libsvdag/src, no undefined
#                        id cited anywhere (check_rules.py);
#   spec.format_constants  libsvdag/src/format.h against the spec's tables
#                        (check_format_constants.py).
# make_worked_example prints the example file (how its dump was made).
if(NOT TARGET svdag_testing)
  message(FATAL_ERROR "tests/spec uses svdag_testing: add it after tests/support")
endif()
set(SVDAG_SPEC_FILE ${CMAKE_CURRENT_SOURCE_DIR}/../../spec/svdag-format.md)
set(SVDAG_REPO_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../..)

# The example file (worked_example.c) is compiled into the two programs of
# this folder that use it; the spec's text (spec_text.c) into the test.
add_executable(make_worked_example make_worked_example.c worked_example.c)
target_link_libraries(make_worked_example PRIVATE svdag)
target_compile_options(make_worked_example PRIVATE ${SVDAG_WARNINGS})

add_executable(test_worked_example test_worked_example.c worked_example.c spec_text.c)
target_link_libraries(test_worked_example PRIVATE svdag_testing svdag)
target_compile_options(test_worked_example PRIVATE ${SVDAG_WARNINGS})
target_compile_definitions(test_worked_example PRIVATE SVDAG_SPEC_PATH="${SVDAG_SPEC_FILE}")
foreach(case
    worked_example_matches_spec_bytes worked_example_satisfies_container_rules
    checksum_test_vectors_hold worked_example_reads_back_as_annotated
    worked_example_streams_as_annotated every_single_byte_corruption_is_detected
    attribute_index_example_in_every_mode coded_geometry_example_matches_spec_bytes)
  add_test(NAME spec.${case} COMMAND test_worked_example ${case})
endforeach()

# The checkers use the Python standard library only. Debian's interpreter is
# preferred (any python3 works); without one they are not registered.
find_program(SVDAG_SPEC_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT SVDAG_SPEC_PYTHON)
  find_program(SVDAG_SPEC_PYTHON NAMES python3)
endif()
if(SVDAG_SPEC_PYTHON)
  add_test(NAME spec.rules
    COMMAND ${SVDAG_SPEC_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_rules.py
            --root ${SVDAG_REPO_ROOT})
  add_test(NAME spec.format_constants
    COMMAND ${SVDAG_SPEC_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_format_constants.py
            --spec ${SVDAG_SPEC_FILE}
            --header ${SVDAG_REPO_ROOT}/libsvdag/src/format.h)
else()
  message(STATUS "tests/spec: no python3, spec.rules and spec.format_constants not registered")
endif()
