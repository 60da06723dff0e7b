# svdag_testing: the one helper library of the C tests (tests/README.md).
#   svdag_testing.h      the harness (CHECK, test_main), deterministic random
#                        numbers, clustered voxels, files and folders read
#   testing_reference.h  a brute-force model of a voxel set and its checks
#   testing_file.h       files assembled section by section, independently
#                        of the library's writer (the colour-codec tests)
#   testing_vox.h        .vox files written in memory, and a .vox model read
#                        into voxels (that part only with svdag_vox)
#   testing_vulkan.h     the main of a test on a Vulkan device (header only:
#                        the tests that include it link svdag_gpu)
add_library(svdag_testing STATIC testing.c testing_reference.c testing_file.c testing_vox.c)
target_include_directories(svdag_testing PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(svdag_testing PUBLIC svdag m)
target_compile_options(svdag_testing PRIVATE ${SVDAG_WARNINGS})
target_compile_definitions(svdag_testing PRIVATE _POSIX_C_SOURCE=200809L)
if(TARGET svdag_vox)
  target_sources(svdag_testing PRIVATE testing_vox_scene.c)
  target_link_libraries(svdag_testing PUBLIC svdag_vox)
  target_compile_definitions(svdag_testing PUBLIC SVDAG_TESTING_HAVE_VOX)
endif()
