# svdag_mesh: mesh and colored point-cloud importer with conservative
# voxelization and color transfer. C API (include/svdag_mesh.h) over C++17:
# Assimp 5.2 (Debian) loads the meshes, Embree 3 answers the closest-point
# queries, stb_image decodes the textures.
find_package(assimp CONFIG QUIET)
find_package(embree 3 CONFIG QUIET)
find_package(Threads REQUIRED)
find_path(SVDAG_STB_INCLUDE_DIR stb/stb_image.h)
if(NOT assimp_FOUND OR NOT embree_FOUND OR NOT SVDAG_STB_INCLUDE_DIR)
  message(STATUS "svdag_mesh: Assimp, Embree 3 or stb_image missing; `svdag voxelize` is not built")
  return()
endif()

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
