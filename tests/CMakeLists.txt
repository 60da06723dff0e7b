add_subdirectory(support)
add_subdirectory(unit)
# Each folder returns early when the part it tests is not built.
foreach(dir vox cli spec codecs mesh openvdb gpu render abi sg)
  add_subdirectory(${dir})
endforeach()

# The folders depend only downward (scripts/check_layers.py): read from the
# CMake code model of this build folder (the query is registered by the
# top-level CMakeLists.txt) and from the sources' quoted includes.
find_program(SVDAG_LAYERS_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(SVDAG_LAYERS_PYTHON)
  add_test(NAME layers.depend_only_downward
    COMMAND ${SVDAG_LAYERS_PYTHON} ${PROJECT_SOURCE_DIR}/scripts/check_layers.py
            --build ${CMAKE_BINARY_DIR} --root ${PROJECT_SOURCE_DIR})
  add_test(NAME layers.the_check_finds_what_points_up
    COMMAND ${SVDAG_LAYERS_PYTHON} ${PROJECT_SOURCE_DIR}/scripts/test_check_layers.py)

  # Every test of this build folder is named <area>.<what it checks>
  # (tests/README.md, scripts/check_test_names.py).
  add_test(NAME tests.names_follow_the_scheme
    COMMAND ${SVDAG_LAYERS_PYTHON} ${PROJECT_SOURCE_DIR}/scripts/check_test_names.py
            --readme ${PROJECT_SOURCE_DIR}/tests/README.md --ctest ${CMAKE_CTEST_COMMAND}
            --build ${CMAKE_BINARY_DIR})
  add_test(NAME tests.the_name_check_refuses_what_breaks_the_scheme
    COMMAND ${SVDAG_LAYERS_PYTHON} ${PROJECT_SOURCE_DIR}/scripts/check_test_names.py
            --readme ${PROJECT_SOURCE_DIR}/tests/README.md --self-test)
endif()

# One style for the tree (.clang-format): a file that drifts fails here, and
# `scripts/check_format.sh --fix` rewrites it.
find_program(SVDAG_CLANG_FORMAT NAMES clang-format-14 clang-format)
if(SVDAG_CLANG_FORMAT)
  add_test(NAME format.clang_format_clean
    COMMAND ${CMAKE_COMMAND} -E env CLANG_FORMAT=${SVDAG_CLANG_FORMAT}
            ${PROJECT_SOURCE_DIR}/scripts/check_format.sh)
else()
  message(STATUS "clang-format not found: the test format.clang_format_clean is not added")
endif()
