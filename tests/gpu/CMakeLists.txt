# Tests of the shared decode header (shaders/svdag_decode.h) as C, and of
# the Vulkan decoders on lavapipe under the validation layer.
# Without the GPU runner (SVDAG_BUILD_GPU=OFF) there is nothing to test here.
if(NOT TARGET svdag_gpu)
  return()
endif()

function(svdag_gpu_test name)
  add_executable(${name} ${name}.c ${ARGN})
  target_link_libraries(${name} PRIVATE svdag_testing svdag_gpu svdag m Threads::Threads)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/libsvdag/src)
  target_compile_options(${name} PRIVATE ${SVDAG_WARNINGS})
  target_compile_definitions(${name} PRIVATE _POSIX_C_SOURCE=200809L
    SVDAG_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    SVDAG_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
endfunction()

svdag_gpu_test(test_decode_layout)
add_test(NAME gpu.decode_header_offsets_match_format_h
  COMMAND test_decode_layout decode_header_offsets_match_format_h)

if(NOT TARGET svdag_vox)
  message(STATUS "tests/gpu: no svdag_vox, the decoder tests are not built")
  return()
endif()
svdag_gpu_test(test_decode_c)
target_link_libraries(test_decode_c PRIVATE svdag_file_patch svdag_vox)
foreach(case header_matches_libsvdag_on_random_scenes header_handles_counter_overflow_tables
             header_decodes_every_codec_like_libsvdag header_reads_images_of_streamed_prefixes
             header_matches_libsvdag_on_every_shared_vox_file)
  add_test(NAME gpu.c.${case} COMMAND test_decode_c ${case})
  set_tests_properties(gpu.c.${case} PROPERTIES SKIP_RETURN_CODE 77)
endforeach()

# The Vulkan decoders run on lavapipe, pinned here as ENVIRONMENT.md says,
# with the validation layer on (the tests fail on any message it reports).
# Lavapipe's LLVM keeps allocations to process exit: no leak check there.
set(svdag_lavapipe_icd /usr/share/vulkan/icd.d/lvp_icd.x86_64.json)
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/xdg-runtime)
set(svdag_gpu_test_env
  "VK_DRIVER_FILES=${svdag_lavapipe_icd}" "VK_ICD_FILENAMES=${svdag_lavapipe_icd}"
  "XDG_RUNTIME_DIR=${CMAKE_CURRENT_BINARY_DIR}/xdg-runtime"
  "ASAN_OPTIONS=detect_leaks=0:abort_on_error=1")

if(NOT TARGET svdag_gpu_output)
  message(STATUS "tests/gpu: no svdag_gpu_output (tools/ not built), the Vulkan tests are not built")
  return()
endif()
svdag_gpu_test(test_vulkan)
target_link_libraries(test_vulkan PRIVATE svdag_gpu_output svdag_vox)
foreach(case vulkan_queries_match_libsvdag_in_every_mode vulkan_decodes_every_codec_like_libsvdag
             vulkan_matches_libsvdag_on_shared_vox_files vulkan_render_matches_the_c_ray_caster
             vulkan_reads_a_section_beyond_128_mib vulkan_options_are_sized_by_the_caller)
  add_test(NAME gpu.${case} COMMAND test_vulkan ${case})
  set_tests_properties(gpu.${case} PROPERTIES SKIP_RETURN_CODE 77 ENVIRONMENT "${svdag_gpu_test_env}")
endforeach()

if(TARGET svdag_tool)
  add_test(NAME gpu.cli COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/cli_gpu.sh $<TARGET_FILE:svdag_tool>
           ${CMAKE_CURRENT_BINARY_DIR}/cli)
  set_tests_properties(gpu.cli PROPERTIES SKIP_RETURN_CODE 77 ENVIRONMENT "${svdag_gpu_test_env}")
endif()

# The GLSL usage documented in shaders/README.md compiles.
find_program(SVDAG_GPU_TEST_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(SVDAG_GPU_TEST_PYTHON)
  add_test(NAME gpu.readme_glsl_examples_compile
    COMMAND ${SVDAG_GPU_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_readme_glsl.py
            $<TARGET_FILE:Vulkan::glslangValidator> ${PROJECT_SOURCE_DIR}/shaders/README.md
            ${PROJECT_SOURCE_DIR}/shaders ${CMAKE_CURRENT_BINARY_DIR}/readme_glsl)
endif()
