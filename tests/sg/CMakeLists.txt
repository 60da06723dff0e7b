# Tests of the spherical-Gaussian light fields (converters/sg, shaders/svdag_sg.h):
# the lobe codec, the pipeline on the shared data at tiny sizes (a few
# seconds each), the GLSL evaluation on lavapipe against C, an independent
# Python model of the evaluation, and the bake-sg / fit-sg / render-sg CLI.
if(NOT TARGET svdag_sg)
  return()
endif()

function(svdag_sg_test name)
  add_executable(${name} ${name}.c)
  target_link_libraries(${name} PRIVATE svdag_testing svdag_sg svdag m Threads::Threads)
  target_compile_options(${name} PRIVATE ${SVDAG_WARNINGS})
  target_compile_definitions(${name} PRIVATE _POSIX_C_SOURCE=200809L
    SVDAG_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data"
    SVDAG_TEST_WORK="${CMAKE_CURRENT_BINARY_DIR}/work")
endfunction()
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/work)

svdag_sg_test(test_sg_codec)
foreach(case half_round_trips_every_finite_half rgb8_lobes_round_trip_within_tolerance
             rgb12_lobes_round_trip_within_tolerance out_of_range_values_are_clamped
             evaluation_is_the_sum_of_the_decoded_lobes)
  add_test(NAME sg.codec.${case} COMMAND test_sg_codec ${case})
endforeach()

svdag_sg_test(test_sg_pipeline)
foreach(case environment_maps_of_the_shared_set_load bad_environment_maps_are_refused
             a_mesh_without_materials_is_refused bake_is_deterministic_for_a_seed_and_any_thread_count
             light_field_files_round_trip_and_reject_damage consistent_fit_orders_lobes_between_neighbours
             side_files_round_trip_every_codec_and_reject_damage lod_elements_are_the_svdag_lod_attribute_indices
             lobes_follow_the_view_on_a_glossy_surface mesh_surfaces_read_metallic_roughness_textures
             options_are_sized_by_the_caller)
  add_test(NAME sg.pipeline.${case} COMMAND test_sg_pipeline ${case})
  set_tests_properties(sg.pipeline.${case} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
endforeach()

# GLSL against C on lavapipe, pinned and under the validation layer as the
# GPU decoder tests are.
if(TARGET svdag_gpu)
  svdag_sg_test(test_sg_vulkan)
  target_link_libraries(test_sg_vulkan PRIVATE svdag_gpu)
  set(sg_lavapipe_icd /usr/share/vulkan/icd.d/lvp_icd.x86_64.json)
  file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/xdg-runtime)
  foreach(case glsl_evaluation_matches_c_for_every_encoding glsl_environment_term_matches_c)
    add_test(NAME sg.vulkan.${case} COMMAND test_sg_vulkan ${case})
    set_tests_properties(sg.vulkan.${case} PROPERTIES SKIP_RETURN_CODE 77 ENVIRONMENT
      "VK_DRIVER_FILES=${sg_lavapipe_icd};VK_ICD_FILENAMES=${sg_lavapipe_icd};XDG_RUNTIME_DIR=${CMAKE_CURRENT_BINARY_DIR}/xdg-runtime;ASAN_OPTIONS=detect_leaks=0:abort_on_error=1")
  endforeach()
endif()

# The independent Python model of the evaluation (Debian's python3 with numpy).
find_program(SVDAG_SG_TEST_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(SVDAG_SG_TEST_PYTHON)
  add_executable(sg_vectors sg_vectors.c)
  target_link_libraries(sg_vectors PRIVATE svdag_testing svdag_sg svdag m)
  target_compile_options(sg_vectors PRIVATE ${SVDAG_WARNINGS})
  add_test(NAME sg.python_model_matches_c
    COMMAND sh -c "$<TARGET_FILE:sg_vectors> ${CMAKE_CURRENT_BINARY_DIR}/work/sg_vectors.json && ${SVDAG_SG_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_sg_model.py ${CMAKE_CURRENT_BINARY_DIR}/work/sg_vectors.json")
endif()

if(TARGET svdag_tool)
  add_test(NAME sg.cli COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/cli_sg.sh $<TARGET_FILE:svdag_tool>
           ${PROJECT_SOURCE_DIR}/../shared/data ${CMAKE_CURRENT_BINARY_DIR}/work/cli)
  set_tests_properties(sg.cli PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
endif()
