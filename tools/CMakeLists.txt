# The `svdag` command-line tool: one source file per subcommand.
set(SVDAG_TOOL_SOURCES
  main.c
  cli_common.c
  cli_options.c
  cli_limits.c
  cli_output.c
  cli_ticker.c
  pointlist.c
  cmd_info.c
  cmd_validate.c
  cmd_build.c
  cmd_extract.c
  cmd_demo.c
  cmd_encode.c
  cmd_compare.c
  cmd_render.c
  # `svdag render`: the ray caster, camera, shading and PNG output.
  render_trace.c
  render_camera.c
  render_shade.c
  render_png.c
  render_options.c
)

# The procedural scene of `svdag demo`, a library of its own because the
# benchmarks generate the same scenes (bench/ links it; it compiles no
# source of this folder).
add_library(svdag_scene STATIC scene_procedural.c)
target_include_directories(svdag_scene PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(svdag_scene PRIVATE ${SVDAG_WARNINGS})
target_compile_definitions(svdag_scene PRIVATE _POSIX_C_SOURCE=200809L)
target_link_libraries(svdag_scene PUBLIC svdag::svdag Threads::Threads m)

# render_png.c and gpu_output.c compile Debian's stb_image_write, whose JPEG
# encoder shifts signed ints past their range (stbiw__jpg_writeBits): UB in
# the dependency that UBSan reports on every JPEG. Those two files are built
# without the shift check; the rest of the tree keeps it.
if(SVDAG_SANITIZE OR SVDAG_BUILD_FUZZ)
  set_source_files_properties(render_png.c gpu_output.c PROPERTIES COMPILE_OPTIONS -fno-sanitize=shift)
endif()

add_executable(svdag_tool ${SVDAG_TOOL_SOURCES})
set_target_properties(svdag_tool PROPERTIES OUTPUT_NAME svdag)
target_compile_options(svdag_tool PRIVATE ${SVDAG_WARNINGS})
target_compile_definitions(svdag_tool PRIVATE _POSIX_C_SOURCE=200809L)
target_link_libraries(svdag_tool PRIVATE svdag_scene svdag::svdag Threads::Threads m)
# What to install for the commands of a part this build leaves out (main.c).
foreach(part MESH SG OPENVDB GPU)
  target_compile_definitions(svdag_tool PRIVATE
    "SVDAG_TOOL_PACKAGES_${part}=\"${SVDAG_PART_PACKAGES_${part}}\"")
endforeach()
# .vox input needs the importer; without it `svdag build x.vox` says so.
if(TARGET svdag_vox)
  target_link_libraries(svdag_tool PRIVATE svdag_vox)
  target_compile_definitions(svdag_tool PRIVATE SVDAG_TOOL_HAVE_VOX)
endif()

install(TARGETS svdag_tool RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# Bash completion; it reads the commands and options from the tool's --help.
install(FILES completion/svdag.bash DESTINATION ${CMAKE_INSTALL_DATADIR}/bash-completion/completions
        RENAME svdag)

# Subcommands that need a converter or the GPU runner are built with its
# library; without it the tool says the command is not available.
if(TARGET svdag_mesh)
  target_sources(svdag_tool PRIVATE cmd_voxelize.c)
  target_link_libraries(svdag_tool PRIVATE svdag_mesh)
  target_compile_definitions(svdag_tool PRIVATE SVDAG_TOOL_HAVE_VOXELIZE)
endif()
# Spherical-Gaussian light fields (converters/sg): bake-sg, fit-sg and
# render-sg, which shares the ray caster of `svdag render`.
if(TARGET svdag_sg)
  target_sources(svdag_tool PRIVATE sg_cli.c cmd_bake_sg.c cmd_fit_sg.c cmd_render_sg.c)
  target_link_libraries(svdag_tool PRIVATE svdag_sg)
  target_compile_definitions(svdag_tool PRIVATE SVDAG_TOOL_HAVE_SG)
endif()
if(TARGET svdag_openvdb)
  target_sources(svdag_tool PRIVATE cmd_convert.c)
  target_link_libraries(svdag_tool PRIVATE svdag_openvdb)
  target_compile_definitions(svdag_tool PRIVATE SVDAG_TOOL_HAVE_CONVERT)
endif()
# Cameras and PNG/EXR files of the GPU ray caster: the tool layer's part of
# GPU rendering, a library that the benchmark and the GPU tests link too.
if(TARGET svdag_gpu)
  add_library(svdag_gpu_output STATIC gpu_output.c)
  target_include_directories(svdag_gpu_output PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(svdag_gpu_output PRIVATE ${SVDAG_WARNINGS})
  target_compile_definitions(svdag_gpu_output PRIVATE _POSIX_C_SOURCE=200809L)
  target_link_libraries(svdag_gpu_output PUBLIC svdag_gpu PRIVATE OpenEXR::OpenEXRCore m)
endif()
if(TARGET svdag_gpu)
  target_sources(svdag_tool PRIVATE cmd_gpu.c)
  target_link_libraries(svdag_tool PRIVATE svdag_gpu svdag_gpu_output)
  target_compile_definitions(svdag_tool PRIVATE SVDAG_TOOL_HAVE_GPU)
endif()

# Man pages: svdag(1) and svdag-COMMAND(1), written from the tool's own
# help (the option tables its parser reads), so they cannot fall out of
# step with it; installed under share/man/man1 (install component "man").
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  set(SVDAG_MAN_DIR ${CMAKE_CURRENT_BINARY_DIR}/man CACHE INTERNAL "where the man pages are built")
  add_custom_command(OUTPUT ${SVDAG_MAN_DIR}/svdag.1
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/make_man_pages.py
            $<TARGET_FILE:svdag_tool> ${SVDAG_MAN_DIR}
    DEPENDS svdag_tool ${CMAKE_CURRENT_SOURCE_DIR}/make_man_pages.py
    COMMENT "Man pages from svdag --help"
    VERBATIM)
  add_custom_target(svdag_man ALL DEPENDS ${SVDAG_MAN_DIR}/svdag.1)
  install(DIRECTORY ${SVDAG_MAN_DIR}/ DESTINATION ${CMAKE_INSTALL_MANDIR}/man1 COMPONENT man
          FILES_MATCHING PATTERN "*.1")
else()
  message(STATUS "tools: no Python 3 interpreter, the man pages are not built")
endif()
