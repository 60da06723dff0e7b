# `svdag render` and the direct traversal API it walks.
#   render.traverse.* the library's traversal calls against the enumeration
#   render.*        the command on a small colored block: exact pixels of
#                   every named view, shading, LOD levels, bad inputs; and
#                   on shared meshes voxelized at 64^3 (skipped without them)
add_executable(test_traverse test_traverse.c)
target_link_libraries(test_traverse PRIVATE svdag_testing svdag)
target_compile_options(test_traverse PRIVATE ${SVDAG_WARNINGS})
foreach(case traversal_matches_enumeration_in_every_mode traversal_matches_enumeration_for_parts
             forged_references_are_refused brick_indices_follow_the_spec_example
             brick_indices_refuse_cells_and_bits_outside_the_brick)
  add_test(NAME render.traverse.${case} COMMAND test_traverse ${case})
endforeach()

if(NOT TARGET svdag_tool)
  return()
endif()
find_program(SVDAG_BASH bash REQUIRED)
add_executable(render_png_probe png_probe.c)
target_link_libraries(render_png_probe PRIVATE m)
target_compile_options(render_png_probe PRIVATE ${SVDAG_WARNINGS})
foreach(case views shading levels bad_inputs mesh)
  add_test(NAME render.${case}
    COMMAND ${SVDAG_BASH} ${CMAKE_CURRENT_SOURCE_DIR}/render_test.sh ${case}
            $<TARGET_FILE:svdag_tool> $<TARGET_FILE:render_png_probe>
            ${CMAKE_CURRENT_BINARY_DIR}/work/${case} ${PROJECT_SOURCE_DIR}/../shared/data)
  set_tests_properties(render.${case} PROPERTIES SKIP_RETURN_CODE 77)
endforeach()
