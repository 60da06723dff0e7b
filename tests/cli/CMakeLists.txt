# Command-line tests of the svdag tool, driven by cli_test.sh (bash). Each
# case builds, extracts, inspects or breaks files in its own folder under
# the build tree. Exit code 77 means skipped (missing python3 or data).
if(NOT TARGET svdag_tool)
  return()
endif()

find_program(SVDAG_BASH bash REQUIRED)
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  set(SVDAG_CLI_PYTHON ${Python3_EXECUTABLE})
else()
  set(SVDAG_CLI_PYTHON python3)
endif()

set(SVDAG_CLI_TEST ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh)
set(SVDAG_CLI_CASES
  text_roundtrip     # build from text, extract back exactly, per option set
  binary_roundtrip   # .svpts in and out
  info_validate      # info and validate, text and json
  bad_inputs         # exit codes and messages for broken command lines and files
  scripting          # --format json everywhere, notes, exit 7 reasons, help, zstd default
)
# scripting also reads the shared sample data (the SG commands' JSON).
foreach(case IN LISTS SVDAG_CLI_CASES)
  add_test(NAME cli.${case}
    COMMAND ${SVDAG_BASH} ${SVDAG_CLI_TEST} ${case} $<TARGET_FILE:svdag_tool>
            ${CMAKE_CURRENT_BINARY_DIR}/work/${case}
            ${CMAKE_CURRENT_SOURCE_DIR}/../../../shared/data)
  set_tests_properties(cli.${case} PROPERTIES
    SKIP_RETURN_CODE 77
    ENVIRONMENT "PYTHON=${SVDAG_CLI_PYTHON}")
endforeach()

# Small hostile files (tests/unit/hostile_files.c), FIFOs, files rewritten
# while in use.
if(TARGET make_hostile_files)
  add_test(NAME cli.hostile_input
    COMMAND ${SVDAG_BASH} ${SVDAG_CLI_TEST} hostile_input $<TARGET_FILE:svdag_tool>
            ${CMAKE_CURRENT_BINARY_DIR}/work/hostile_input $<TARGET_FILE:make_hostile_files>)
  set_tests_properties(cli.hostile_input PROPERTIES
    SKIP_RETURN_CODE 77
    ENVIRONMENT "PYTHON=${SVDAG_CLI_PYTHON}")
endif()

# Every shared .vox model: build, validate, and extract exactly the voxels
# and colors the importer gives (vox_dump prints those).
if(TARGET svdag_vox)
  add_executable(cli_vox_dump vox_dump.c)
  target_compile_options(cli_vox_dump PRIVATE ${SVDAG_WARNINGS})
  target_link_libraries(cli_vox_dump PRIVATE svdag_vox)
  add_test(NAME cli.vox_build_matches_importer
    COMMAND ${SVDAG_BASH} ${SVDAG_CLI_TEST} vox $<TARGET_FILE:svdag_tool>
            ${CMAKE_CURRENT_BINARY_DIR}/work/vox $<TARGET_FILE:cli_vox_dump>
            ${CMAKE_CURRENT_SOURCE_DIR}/../../../shared/data/vox)
  set_tests_properties(cli.vox_build_matches_importer PROPERTIES SKIP_RETURN_CODE 77)
endif()

# Files that expand to more than any limit allows (make_solid_cube writes a
# valid 3.4 KB file of 2^63 voxels), and interrupted writes.
if(TARGET make_solid_cube)
  add_test(NAME cli.expansion_limits
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/cli_expansion_test.sh $<TARGET_FILE:svdag_tool>
            $<TARGET_FILE:make_solid_cube> ${CMAKE_CURRENT_BINARY_DIR}/work/expansion)
  set_tests_properties(cli.expansion_limits PROPERTIES TIMEOUT 120)
endif()

# The man pages (tools/make_man_pages.py) as `cmake --install` places them:
# one per command, each naming every option of the command's --help.
if(TARGET svdag_man)
  add_test(NAME cli.man_pages
    COMMAND ${SVDAG_CLI_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_man_pages.py
            $<TARGET_FILE:svdag_tool> ${CMAKE_COMMAND} ${PROJECT_BINARY_DIR}
            ${CMAKE_INSTALL_MANDIR}/man1 ${CMAKE_CURRENT_BINARY_DIR}/work/man_pages)
endif()
