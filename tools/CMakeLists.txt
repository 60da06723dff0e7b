# The `svdag` command-line tool: one source file per subcommand.
set(SVDAG_TOOL_SOURCES
  main.c
  cli_common.c
  pointlist.c
  cmd_info.c
  cmd_validate.c
  cmd_build.c
  cmd_extract.c
)
# `svdag demo` (cmd_demo.c with the procedural scene) is written separately;
# the tool builds without it until it lands.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_demo.c)
  list(APPEND SVDAG_TOOL_SOURCES cmd_demo.c scene_procedural.c)
  set(SVDAG_TOOL_HAVE_DEMO ON)
endif()

add_executable(svdag_tool ${SVDAG_TOOL_SOURCES})
set_target_properties(svdag_tool PROPERTIES OUTPUT_NAME svdag)
target_compile_options(svdag_tool PRIVATE ${SVDAG_WARNINGS})
target_compile_definitions(svdag_tool PRIVATE _POSIX_C_SOURCE=200809L)
target_link_libraries(svdag_tool PRIVATE svdag::svdag)
if(SVDAG_TOOL_HAVE_DEMO)
  find_package(Threads REQUIRED)
  target_compile_definitions(svdag_tool PRIVATE SVDAG_TOOL_HAVE_DEMO)
  target_link_libraries(svdag_tool PRIVATE Threads::Threads m)
endif()
# .vox input needs the importer; without it `svdag build x.vox` says so.
if(TARGET svdag_vox)
  target_link_libraries(svdag_tool PRIVATE svdag_vox)
  target_compile_definitions(svdag_tool PRIVATE SVDAG_TOOL_HAVE_VOX)
endif()

install(TARGETS svdag_tool RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# Optional subcommands. Each cmd_<name>.c is added when it exists; the ones
# that need a converter or the GPU runner also need its library target.
# Helpers a command needs beyond its own file go into tools/<name>_*.c and
# are listed in SVDAG_TOOL_EXTRA_<NAME> below by the command's owner.
foreach(name encode compare render)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_${name}.c)
    string(TOUPPER ${name} upper)
    target_sources(svdag_tool PRIVATE cmd_${name}.c)
    target_compile_definitions(svdag_tool PRIVATE SVDAG_TOOL_HAVE_${upper})
  endif()
endforeach()
# `svdag render`: the ray caster, camera, shading and PNG output beside
# cmd_render.c; threads for the pixel loop.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_render.c)
  target_sources(svdag_tool PRIVATE render_trace.c render_camera.c render_shade.c render_png.c)
  find_package(Threads REQUIRED)
  target_link_libraries(svdag_tool PRIVATE Threads::Threads m)
endif()
if(TARGET svdag_mesh AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_voxelize.c)
  target_sources(svdag_tool PRIVATE cmd_voxelize.c)
  target_link_libraries(svdag_tool PRIVATE svdag_mesh)
  target_compile_definitions(svdag_tool PRIVATE SVDAG_TOOL_HAVE_VOXELIZE)
endif()
if(TARGET svdag_openvdb AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_convert.c)
  target_sources(svdag_tool PRIVATE cmd_convert.c)
  target_link_libraries(svdag_tool PRIVATE svdag_openvdb)
  target_compile_definitions(svdag_tool PRIVATE SVDAG_TOOL_HAVE_CONVERT)
endif()
# Cameras and PNG/EXR files of the GPU ray caster: the tool layer's part of
# GPU rendering, a library that the benchmark and the GPU tests link too.
if(TARGET svdag_gpu)
  find_package(OpenEXR 3 CONFIG REQUIRED)
  add_library(svdag_gpu_output STATIC gpu_output.c)
  target_include_directories(svdag_gpu_output PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(svdag_gpu_output PRIVATE ${SVDAG_WARNINGS})
  target_compile_definitions(svdag_gpu_output PRIVATE _POSIX_C_SOURCE=200809L)
  target_link_libraries(svdag_gpu_output PUBLIC svdag_gpu PRIVATE OpenEXR::OpenEXRCore m)
endif()
if(TARGET svdag_gpu AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_gpu.c)
  target_sources(svdag_tool PRIVATE cmd_gpu.c)
  target_link_libraries(svdag_tool PRIVATE svdag_gpu svdag_gpu_output)
  target_compile_definitions(svdag_tool PRIVATE SVDAG_TOOL_HAVE_GPU)
endif()
