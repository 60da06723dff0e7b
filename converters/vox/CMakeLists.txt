# svdag_vox: MagicaVoxel .vox importer (C11; libsvdag's header for its result,
# error and allocator types).
add_library(svdag_vox
  src/vox_context.c
  src/byte_cursor.c
  src/chunk_parse.c
  src/scene_nodes.c
  src/metadata_chunks.c
  src/transform.c
  src/scene_graph.c
  src/voxel_placement.c
  src/default_palette.c
  src/vox_load.c
)
add_library(svdag::vox ALIAS svdag_vox)
target_include_directories(svdag_vox PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_options(svdag_vox PRIVATE ${SVDAG_WARNINGS})
# svdag.h for svdag_result, svdag_error and svdag_allocator only.
target_link_libraries(svdag_vox PUBLIC svdag::svdag)
