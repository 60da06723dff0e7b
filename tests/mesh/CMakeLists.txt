# Tests of the mesh and point-cloud importer (converters/mesh). The shared
# data is read from ../shared/data beside the repository; cases that need it
# report "skipped" (exit code 77) when it is absent. Small bad inputs are
# written into the build folder at test time.
if(NOT TARGET svdag_mesh)
  return()
endif()
if(NOT DEFINED SVDAG_TEST_DATA_DIR)
  set(SVDAG_TEST_DATA_DIR "${CMAKE_SOURCE_DIR}/../shared/data")
endif()

add_executable(mesh_test mesh_test.cpp)
target_link_libraries(mesh_test PRIVATE svdag_mesh svdag::svdag assimp::assimp)
target_include_directories(mesh_test PRIVATE ${SVDAG_STB_INCLUDE_DIR})
target_compile_options(mesh_test PRIVATE ${SVDAG_CXX_WARNINGS})

set(MESH_TEST_WORK ${CMAKE_CURRENT_BINARY_DIR}/work)
file(MAKE_DIRECTORY ${MESH_TEST_WORK})
foreach(case watertight colors parts determinism bad_inputs points normals hostile_inputs
             options_are_sized_by_the_caller)
  add_test(NAME mesh.${case} COMMAND mesh_test ${case} ${SVDAG_TEST_DATA_DIR} ${MESH_TEST_WORK})
  set_tests_properties(mesh.${case} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120)
endforeach()

if(TARGET svdag_tool)
  add_test(NAME mesh.cli COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/cli_voxelize_test.sh
           $<TARGET_FILE:svdag_tool> ${SVDAG_TEST_DATA_DIR} ${MESH_TEST_WORK})
  set_tests_properties(mesh.cli PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120)
endif()
