# svdag_gpu: the Vulkan runner of the GLSL decoders in shaders/ (C11).
# The compute shaders are compiled to SPIR-V with glslangValidator at build
# time and linked in as arrays, so the library needs no files at run time.
# Vulkan and glslang are found by cmake/SvdagDependencies.cmake (SVDAG_WITH_GPU).

set(SVDAG_SHADER_DIR ${PROJECT_SOURCE_DIR}/shaders)
set(spirv_dir ${CMAKE_CURRENT_BINARY_DIR}/spirv)
file(MAKE_DIRECTORY ${spirv_dir})
set(spirv_headers)
foreach(shader query decode render sg_eval)
  set(src ${SVDAG_SHADER_DIR}/svdag_${shader}.comp)
  set(out ${spirv_dir}/svdag_${shader}_comp.h)
  add_custom_command(OUTPUT ${out}
    COMMAND Vulkan::glslangValidator -V --target-env vulkan1.2 -I${SVDAG_SHADER_DIR}
            --vn svdag_${shader}_comp -o ${out} ${src}
    DEPENDS ${src} ${SVDAG_SHADER_DIR}/svdag_decode.h ${SVDAG_SHADER_DIR}/svdag_sg.h
    COMMENT "glslang: svdag_${shader}.comp to SPIR-V"
    VERBATIM)
  list(APPEND spirv_headers ${out})
endforeach()
add_custom_target(svdag_spirv DEPENDS ${spirv_headers})

add_library(svdag_gpu STATIC svdag_gpu.c svdag_gpu_image.c svdag_gpu_sg.c ${spirv_headers})
add_dependencies(svdag_gpu svdag_spirv)
target_include_directories(svdag_gpu PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}> $<BUILD_INTERFACE:${SVDAG_SHADER_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
target_compile_options(svdag_gpu PRIVATE ${SVDAG_WARNINGS})
# setenv, opendir, getpid, clock_gettime
target_compile_definitions(svdag_gpu PRIVATE _POSIX_C_SOURCE=200809L)
target_link_libraries(svdag_gpu PUBLIC svdag::svdag
  PRIVATE Vulkan::Vulkan PkgConfig::ZSTD m)

# svdag_gpu.h includes the shared C/GLSL decode header; svdag_gpu_sg.h's
# users include the lobe header beside it.
svdag_install_component(gpu TARGET svdag_gpu
  DESCRIPTION "Vulkan runner of the svdag GLSL decoders"
  HEADERS svdag_gpu.h svdag_gpu_image.h svdag_gpu_sg.h
    ${SVDAG_SHADER_DIR}/svdag_decode.h ${SVDAG_SHADER_DIR}/svdag_sg.h
  DEPENDENCIES "Vulkan"
  PKG_TARGETS "ZSTD=libzstd"
  PC_REQUIRES_PRIVATE vulkan libzstd
  PC_LIBS_PRIVATE -lm)
