# svdag_sg: spherical-Gaussian light fields of voxelized meshes (bake, fit,
# streams, side files). C API (include/svdag_sg_pipeline.h) over C++17:
# Embree 3 traces the paths, OpenEXR and stb_image read the environment
# maps, zstd compresses the side files; the lobe codec is C11 over the
# shared C/GLSL header shaders/svdag_sg.h. Built with the mesh importer,
# whose voxels and materials it uses. Added when OpenEXR was found too
# (SVDAG_WITH_SG, cmake/SvdagDependencies.cmake).

add_library(svdag_sg
  src/common.cpp
  src/env_map.cpp
  src/stb_hdr.c
  src/octahedral.cpp
  src/tracer.cpp
  src/bake.cpp
  src/light_field.cpp
  src/api.cpp
  src/sg_codec.c
  src/fit_free.cpp
  src/fit_baselines.cpp
  src/stream.cpp
  src/fit.cpp
  src/sg_file.cpp
  src/image_io.cpp
)
add_library(svdag::sg ALIAS svdag_sg)
target_include_directories(svdag_sg PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE src ${PROJECT_SOURCE_DIR}/shaders ${SVDAG_STB_INCLUDE_DIR})
target_compile_options(svdag_sg PRIVATE
  $<$<COMPILE_LANGUAGE:CXX>:${SVDAG_CXX_WARNINGS}>
  $<$<COMPILE_LANGUAGE:C>:${SVDAG_WARNINGS}>)
target_compile_definitions(svdag_sg PRIVATE _POSIX_C_SOURCE=200809L)
target_link_libraries(svdag_sg PUBLIC svdag::svdag svdag_mesh
  PRIVATE embree OpenEXR::OpenEXR PkgConfig::ZSTD Threads::Threads m)
# The C tool links this static C++ library: it needs the C++ runtime.
set_target_properties(svdag_sg PROPERTIES LINKER_LANGUAGE CXX)
target_link_libraries(svdag_sg PRIVATE stdc++)

svdag_install_component(sg TARGET svdag_sg CXX
  DESCRIPTION "Spherical-Gaussian light fields of voxelized meshes, svdag SDK (Embree 3, OpenEXR)"
  HEADERS include/svdag_sg_pipeline.h
  COMPONENTS mesh
  DEPENDENCIES "Threads" "embree 3 CONFIG" "OpenEXR 3 CONFIG"
  PKG_TARGETS "ZSTD=libzstd"
  PC_REQUIRES_PRIVATE OpenEXR libzstd
  PC_LIBS_PRIVATE -lembree3 -lstdc++ -pthread -lm)
