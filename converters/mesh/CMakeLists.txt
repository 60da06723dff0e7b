# svdag_mesh: mesh and colored point-cloud importer with conservative
# voxelization and color transfer. C API (include/svdag_mesh.h) over C++17:
# Assimp 5.2 (Debian) loads the meshes, Embree 3 answers the closest-point
# queries, stb_image decodes the textures. Added when they were found
# (SVDAG_WITH_MESH, cmake/SvdagDependencies.cmake).

add_library(svdag_mesh
  src/api.cpp
  src/load_assimp.cpp
  src/load_ply_points.cpp
  src/obj_libraries.cpp
  src/estimate.cpp
  src/ply_format.cpp
  src/load_ply_mesh.cpp
  src/texture_files.cpp
  src/texture.cpp
  src/color_transfer.cpp
  src/voxelize.cpp
  src/surface.cpp
  src/stb_image_impl.c
)
add_library(svdag::mesh ALIAS svdag_mesh)
target_include_directories(svdag_mesh PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_include_directories(svdag_mesh PRIVATE src ${SVDAG_STB_INCLUDE_DIR})
target_compile_options(svdag_mesh PRIVATE
  $<$<COMPILE_LANGUAGE:CXX>:${SVDAG_CXX_WARNINGS}>)
target_link_libraries(svdag_mesh PUBLIC svdag::svdag PRIVATE assimp::assimp embree Threads::Threads)
# The C tool links this static C++ library: it needs the C++ runtime.
set_target_properties(svdag_mesh PROPERTIES LINKER_LANGUAGE CXX)
target_link_libraries(svdag_mesh PRIVATE stdc++)

svdag_install_component(mesh TARGET svdag_mesh CXX
  DESCRIPTION "Mesh and colored point-cloud voxelizer of the svdag SDK (Assimp, Embree 3)"
  HEADERS include/svdag_mesh.h
  DEPENDENCIES "Threads" "assimp CONFIG" "embree 3 CONFIG"
  PC_REQUIRES_PRIVATE assimp
  PC_LIBS_PRIVATE -lembree3 -lstdc++ -pthread -lm)
