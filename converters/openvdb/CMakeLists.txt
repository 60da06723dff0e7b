# svdag_openvdb: .vdb/.nvdb <-> .svdag converters (C++17 over OpenVDB 10 and
# the header-only NanoVDB of the same release), with a plain C interface
# (include/svdag_openvdb.h). OpenVDB, zlib and blosc are found by
# cmake/SvdagDependencies.cmake (SVDAG_WITH_OPENVDB).

# OpenVDB headers compile slowly (~20 s per file at -O2): only
# vdb_read.cpp and vdb_write.cpp include them; NanoVDB is in nvdb_read.cpp.
add_library(svdag_openvdb STATIC
  src/vdb_api.cpp
  src/voxel_sink.cpp
  src/vdb_layout.cpp
  src/vdb_read.cpp
  src/vdb_write.cpp
  src/nvdb_file.cpp
  src/nvdb_read.cpp
)
add_library(svdag::openvdb ALIAS svdag_openvdb)
target_include_directories(svdag_openvdb PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_options(svdag_openvdb PRIVATE ${SVDAG_CXX_WARNINGS})
# Hidden visibility keeps OpenVDB's weak template instantiations made here
# from being exported by a shared object that links this library (a Python
# module): libopenvdb would bind to those copies and crash in initialize().
# Only the C functions of svdag_openvdb.h carry default visibility.
set_target_properties(svdag_openvdb PROPERTIES
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)
# NanoVDB is header-only: its ZIP and BLOSC codecs exist when the including
# code enables them and links zlib and blosc, which OpenVDB needs anyway.
target_compile_definitions(svdag_openvdb PRIVATE NANOVDB_USE_ZIP NANOVDB_USE_BLOSC)
target_link_libraries(svdag_openvdb
  PUBLIC svdag::svdag
  PRIVATE OpenVDB::openvdb ZLIB::ZLIB PkgConfig::BLOSC)
# Whatever links this archive (the svdag tool, a Python module) must not
# export the OpenVDB template instantiations compiled into it: OpenVDB
# declares its classes with default visibility, so hidden visibility alone
# does not hide them, and libopenvdb binds to exported copies and crashes in
# openvdb::initialize() (ENVIRONMENT.md). --exclude-libs keeps every symbol of
# this archive out of the dynamic symbol table of the final binary.
target_link_options(svdag_openvdb INTERFACE "LINKER:--exclude-libs,libsvdag_openvdb.a")

# The installed config finds OpenVDB the way SvdagDependencies.cmake does:
# CONFIG packages first, then OpenVDB's Find module.
svdag_install_component(openvdb TARGET svdag_openvdb CXX
  DESCRIPTION "OpenVDB and NanoVDB converters of the svdag SDK (OpenVDB 10)"
  HEADERS include/svdag_openvdb.h
  MODULE_PATH ${SVDAG_OPENVDB_MODULE_DIR}
  DEPENDENCIES ${SVDAG_DEPS_OPENVDB}
  PKG_TARGETS "BLOSC=blosc"
  PC_REQUIRES_PRIVATE tbb Imath blosc zlib
  PC_LIBS_PRIVATE -lopenvdb -lstdc++ -pthread -lm "-Wl,--exclude-libs,libsvdag_openvdb.a")
