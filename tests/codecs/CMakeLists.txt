# Colour-codec tests: hand-built golden bytes and corrupt streams
# (test_codec_golden), round trips, chunking, LOD, re-encoding, allocation
# failures and the shared .vox files (test_codec_roundtrip), and the CLI
# (encode, compare, info). Each test function is its own CTest test.

function(svdag_codec_test name)
  add_executable(${name} ${name}.c)
  target_link_libraries(${name} PRIVATE svdag_testing m Threads::Threads)
  target_compile_options(${name} PRIVATE ${SVDAG_WARNINGS})
  target_compile_definitions(${name} PRIVATE
    SVDAG_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data" _POSIX_C_SOURCE=200809L)
  # codecs.<executable without test_ and codec_>.<function> (tests/README.md)
  string(REGEX REPLACE "^test_(codec_)?" "" what ${name})
  foreach(case ${ARGN})
    add_test(NAME codecs.${what}.${case} COMMAND ${name} ${case})
  endforeach()
endfunction()

svdag_codec_test(test_codec_golden
  legacy_golden_bpw0_to_4_decode_exactly legacy_golden_macro_block_boundary
  legacy_golden_exact_multiple_of_macro_size
  legacy_encoder_exact_multiple_gives_no_empty_macro_block
  legacy_corrupt_payloads_are_rejected_with_their_rule
  fixed_ia_golden_decodes_and_corruptions_are_rejected coded_stream_header_rules
  spec_worked_example_matches_the_golden_bytes damaged_payloads_never_read_out_of_bounds)
target_compile_definitions(test_codec_golden PRIVATE SVDAG_SPEC="${PROJECT_SOURCE_DIR}/spec/svdag-format.md")

svdag_codec_test(test_codec_roundtrip
  round_trips_meet_the_bound_for_every_color legacy_ib_at_bound_zero_is_lossless_within_the_raw_size
  encoders_are_deterministic_across_thread_counts chunked_streams_decode_like_unchunked_ones
  lod_node_colors_decode_at_every_level reencode_round_trips_and_keeps_other_sections
  every_allocation_failure_is_reported_cleanly streamed_coded_files_decode_once_complete
  empty_streams_encode_and_open stream_with_an_unknown_section_codec_is_listed_not_decodable
  color_reports_need_their_struct_size)
# svdag_testing brings svdag_vox (and SVDAG_TESTING_HAVE_VOX) when it is built.
if(TARGET svdag_vox)
  add_test(NAME codecs.roundtrip.every_shared_vox_file_round_trips_within_the_bound
    COMMAND test_codec_roundtrip every_shared_vox_file_round_trips_within_the_bound)
  set_tests_properties(codecs.roundtrip.every_shared_vox_file_round_trips_within_the_bound
    PROPERTIES SKIP_RETURN_CODE 77)
endif()

# Size, reported bound and rate of every encoder on every shared .vox model
# and on the shared meshes voxelized at 128^3 by the fixture (issue 11).
if(TARGET svdag_vox)
  svdag_codec_test(test_codec_bounds)
  set(svdag_bounds_meshes ${CMAKE_CURRENT_BINARY_DIR}/work/bounds-meshes)
  # The sanitizer build runs every model and codec at three bounds of the
  # seven (tests/README.md, "The sanitizer build"); the Release build all.
  if(SVDAG_SANITIZE)
    set(svdag_bounds_share --sanitizer-subset)
  else()
    set(svdag_bounds_share)
  endif()
  foreach(case palette_scene_of_the_report_stays_within_raw_and_says_what_it_missed
               every_shared_vox_model_within_raw_reported_and_monotone
               voxelized_shared_meshes_within_raw_reported_and_monotone)
    add_test(NAME codecs.bounds.${case}
             COMMAND test_codec_bounds ${case} ${svdag_bounds_meshes} ${svdag_bounds_share})
    set_tests_properties(codecs.bounds.${case} PROPERTIES SKIP_RETURN_CODE 77)
  endforeach()
  if(TARGET svdag_tool)
    find_program(SVDAG_CODECS_BASH bash REQUIRED)
    add_test(NAME codecs.voxelize_meshes
             COMMAND ${SVDAG_CODECS_BASH} ${CMAKE_CURRENT_SOURCE_DIR}/voxelize_meshes.sh
                     $<TARGET_FILE:svdag_tool> ${PROJECT_SOURCE_DIR}/../shared/data
                     ${svdag_bounds_meshes})
    set_tests_properties(codecs.voxelize_meshes PROPERTIES FIXTURES_SETUP codec_bounds_meshes)
    set_tests_properties(
      codecs.bounds.voxelized_shared_meshes_within_raw_reported_and_monotone
      PROPERTIES FIXTURES_REQUIRED codec_bounds_meshes)
  endif()
endif()

# The native codec (spec 9.6): worked example, rules, round trips, threads.
svdag_codec_test(test_native
  spec_worked_example_decodes_to_the_stated_colours spec_dump_matches_the_hand_built_bytes
  spec_literal_example_decodes_and_matches_the_dump corrupt_payloads_are_rejected_with_their_rule
  every_truncation_of_a_payload_is_rejected round_trip_meets_the_bound_for_every_colour
  edge_sizes_round_trip encoding_is_the_same_for_any_thread_count single_and_sorted_decodes_match_the_whole_stream
  every_single_byte_corruption_of_a_native_file_is_detected_or_harmless)
target_compile_definitions(test_native PRIVATE SVDAG_SPEC="${PROJECT_SOURCE_DIR}/spec/svdag-format.md")

# The CLI: svdag encode, compare, info on coded files.
if(TARGET svdag_tool)
  find_program(SVDAG_CODECS_BASH bash REQUIRED)
  add_test(NAME codecs.cli_encode_compare_info
    COMMAND ${SVDAG_CODECS_BASH} ${CMAKE_CURRENT_SOURCE_DIR}/cli_codecs.sh
            $<TARGET_FILE:svdag_tool> ${CMAKE_CURRENT_BINARY_DIR}/work/cli)
endif()
