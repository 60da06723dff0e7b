# Converter tests: .vdb/.nvdb -> .svdag -> .vdb through `svdag convert`,
# checked by vdb_check, which reads every file with OpenVDB itself (NanoVDB
# files with NanoVDB's reader). Cases that need ../shared/data skip (77)
# when it is absent.
if(NOT TARGET svdag_openvdb OR NOT TARGET svdag_tool)
  return()
endif()


add_executable(vdb_check vdb_check.cpp)
target_compile_options(vdb_check PRIVATE ${SVDAG_CXX_WARNINGS})
target_link_libraries(vdb_check PRIVATE OpenVDB::openvdb ZLIB::ZLIB PkgConfig::BLOSC)

# NanoVDB files in the layouts of NanoVDB 32.5+ and fVDB (batches, index
# grids, raw buffers, unnamed grids), written with NanoVDB's own headers.
add_executable(nvdb_make nvdb_make.cpp)
target_compile_options(nvdb_make PRIVATE ${SVDAG_CXX_WARNINGS})
target_link_libraries(nvdb_make PRIVATE ZLIB::ZLIB PkgConfig::BLOSC)

# The C API's options structs (svdag.h's "Growable structs").
add_executable(test_vdb_options test_vdb_options.c)
target_link_libraries(test_vdb_options PRIVATE svdag_testing svdag_openvdb svdag)
target_compile_options(test_vdb_options PRIVATE ${SVDAG_WARNINGS})
target_compile_definitions(test_vdb_options PRIVATE _POSIX_C_SOURCE=200809L
  SVDAG_TEST_WORK="${CMAKE_CURRENT_BINARY_DIR}/work_options")
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/work_options)
foreach(case options_are_sized_by_the_caller)
  add_test(NAME openvdb.vdb_options.${case} COMMAND test_vdb_options ${case})
endforeach()

set(SVDAG_VDB_DATA ${PROJECT_SOURCE_DIR}/../shared/data/vdb)
foreach(case grids smoke sphere rocks smoke_blosc vec_grid scene errors lod pyopenvdb
        tiles roundtrip points multigrid nvdb_batch nvdb_index nvdb_unnamed huge_tile openvdb_crash openvdb_metadata)
  add_test(NAME openvdb.${case}
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/convert_test.sh ${case}
            $<TARGET_FILE:svdag_tool> $<TARGET_FILE:vdb_check> ${SVDAG_VDB_DATA}
            ${CMAKE_CURRENT_BINARY_DIR}/work_${case} $<TARGET_FILE:nvdb_make>
            $<TARGET_FILE:make_solid_cube>)
  set_tests_properties(openvdb.${case} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120)
endforeach()
