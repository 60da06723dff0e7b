# Tests of the MagicaVoxel importer (converters/vox). The real-file tests read
# ../shared/data/vox relative to the repository root and report "skipped"
# (exit code 77) when it is absent.
if(NOT DEFINED SVDAG_TEST_DATA_DIR)
  set(SVDAG_TEST_DATA_DIR "${CMAKE_SOURCE_DIR}/../shared/data")
endif()

add_library(vox_test_util STATIC vox_test_util.c)
target_link_libraries(vox_test_util PUBLIC svdag_vox)
target_compile_options(vox_test_util PRIVATE ${SVDAG_WARNINGS})

foreach(test_name vox_synthetic_test vox_real_files_test vox_fuzz_test)
  add_executable(${test_name} ${test_name}.c)
  target_link_libraries(${test_name} PRIVATE vox_test_util svdag_vox)
  target_compile_options(${test_name} PRIVATE ${SVDAG_WARNINGS})
endforeach()
# opendir/readdir
target_compile_definitions(vox_real_files_test PRIVATE _POSIX_C_SOURCE=200809L)
find_library(VOX_TEST_LIBM m)
if(VOX_TEST_LIBM)
  target_link_libraries(vox_real_files_test PRIVATE ${VOX_TEST_LIBM})
endif()

add_test(NAME vox_synthetic COMMAND vox_synthetic_test)
set_tests_properties(vox_synthetic PROPERTIES WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
add_test(NAME vox_real_files COMMAND vox_real_files_test ${SVDAG_TEST_DATA_DIR}/vox)
add_test(NAME vox_fuzz COMMAND vox_fuzz_test ${SVDAG_TEST_DATA_DIR}/vox)
set_tests_properties(vox_real_files PROPERTIES SKIP_RETURN_CODE 77)
