# Tests of the MagicaVoxel importer (converters/vox). The real-file tests read
# ../shared/data/vox relative to the repository root and report "skipped"
# (exit code 77) when it is absent.
if(NOT DEFINED SVDAG_TEST_DATA_DIR)
  set(SVDAG_TEST_DATA_DIR "${CMAKE_SOURCE_DIR}/../shared/data")
endif()

foreach(test_name vox_synthetic_test vox_real_files_test vox_fuzz_test)
  add_executable(${test_name} ${test_name}.c)
  target_link_libraries(${test_name} PRIVATE svdag_testing svdag_vox)
  target_compile_options(${test_name} PRIVATE ${SVDAG_WARNINGS})
endforeach()
# opendir/readdir
target_compile_definitions(vox_real_files_test PRIVATE _POSIX_C_SOURCE=200809L)
find_library(VOX_TEST_LIBM m)
if(VOX_TEST_LIBM)
  target_link_libraries(vox_real_files_test PRIVATE ${VOX_TEST_LIBM})
endif()

add_test(NAME vox.synthetic COMMAND vox_synthetic_test)
set_tests_properties(vox.synthetic PROPERTIES WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
add_test(NAME vox.real_files COMMAND vox_real_files_test ${SVDAG_TEST_DATA_DIR}/vox)
add_test(NAME vox.fuzz COMMAND vox_fuzz_test ${SVDAG_TEST_DATA_DIR}/vox)
set_tests_properties(vox.real_files PROPERTIES SKIP_RETURN_CODE 77)
