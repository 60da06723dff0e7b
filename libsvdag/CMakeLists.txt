# zstd (PkgConfig::ZSTD) and Threads come from cmake/SvdagDependencies.cmake.
add_library(svdag
  src/result.c
  src/alloc.c
  src/checksum.c
  src/morton.c
  src/parallel.c
  src/radix_sort.c
  src/builder.c
  src/dag_build.c
  src/dag_stream.c
  src/occupancy.c
  src/geometry_coded_write.c
  src/geometry_coded_read.c
  src/writer.c
  src/file_io.c
  src/reader.c
  src/validate_report.c
  src/reader_lazy.c
  src/reader_file.c
  src/validate.c
  src/counters.c
  src/attributes.c
  src/query.c
  src/filter.c
  src/query_index.c
  src/accessor.c
  src/traverse.c
  src/metadata.c
  src/metadata_keys.c
  src/color_codec.c
  src/coded_stream.c
  src/block_fit.c
  src/block_cut.c
  src/codec_legacy_ib.c
  src/codec_fixed_ia.c
  src/codec_native.c
  src/codec_native_encode.c
  src/codec_native_fit.c
  src/codec_native_segment.c
  src/reencode.c
)
add_library(svdag::svdag ALIAS svdag)
target_include_directories(svdag PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_options(svdag PRIVATE ${SVDAG_WARNINGS})
# The library implements the experimental tier too (svdag.h).
target_compile_definitions(svdag PRIVATE SVDAG_BUILDING SVDAG_EXPERIMENTAL _POSIX_C_SOURCE=200809L)
set_target_properties(svdag PROPERTIES C_VISIBILITY_PRESET hidden
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
target_link_libraries(svdag PRIVATE PkgConfig::ZSTD Threads::Threads m)

# ---- installation: headers, library, CMake package, pkg-config file ----
include(CMakePackageConfigHelpers)

get_target_property(svdag_library_type svdag TYPE)
if(svdag_library_type STREQUAL "SHARED_LIBRARY")
  set(SVDAG_PACKAGE_STATIC FALSE)
  # svdag.h picks dllimport on Windows only when told the library is shared.
  target_compile_definitions(svdag PUBLIC SVDAG_SHARED)
  set(SVDAG_PC_DEFINES " -DSVDAG_SHARED")
else()
  set(SVDAG_PACKAGE_STATIC TRUE)
  set(SVDAG_PC_DEFINES "")
endif()

install(TARGETS svdag EXPORT svdagTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES include/svdag.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

set(svdag_cmake_dir ${SVDAG_INSTALL_CMAKEDIR})
install(EXPORT svdagTargets NAMESPACE svdag:: DESTINATION ${svdag_cmake_dir})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/svdagConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/svdagConfig.cmake
  INSTALL_DESTINATION ${svdag_cmake_dir})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/svdagConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/svdagConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/svdagConfigVersion.cmake
  DESTINATION ${svdag_cmake_dir})

# A program built with the .pc's flags finds a shared libsvdag installed
# outside the loader's paths (a staged or /opt prefix) without
# LD_LIBRARY_PATH; a static one needs no rpath.
if(NOT SVDAG_PACKAGE_STATIC AND SVDAG_PKGCONFIG_RPATH)
  set(SVDAG_PC_RPATH " -Wl,-rpath,\${libdir}")
else()
  set(SVDAG_PC_RPATH "")
endif()
configure_file(${PROJECT_SOURCE_DIR}/cmake/svdag.pc.in
  ${CMAKE_CURRENT_BINARY_DIR}/svdag.pc @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/svdag.pc
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

# The debug-info copy the ABI check reads (tests/abi).
if(SVDAG_BUILD_TESTS)
  add_subdirectory(abi)
endif()
