# svdag_file_patch (taking valid files apart and putting them back together)
# and svdag_malformed (the catalogue of malicious files made with it) come
# from conformance/catalogue, which the vector generator links too.

# One executable per area; each test function is its own CTest test,
# unit.<executable without test_>.<function> (tests/README.md).
function(svdag_unit_test name)
  add_executable(${name} ${name}.c)
  target_link_libraries(${name} PRIVATE svdag_testing svdag m Threads::Threads)
  target_compile_options(${name} PRIVATE ${SVDAG_WARNINGS})
  target_compile_definitions(${name} PRIVATE
    SVDAG_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    SVDAG_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
  string(REGEX REPLACE "^test_" "" what ${name})
  foreach(case ${ARGN})
    add_test(NAME unit.${what}.${case} COMMAND ${name} ${case})
  endforeach()
endfunction()

svdag_unit_test(test_builder_queries
  builder_matches_reference_in_every_mode single_voxel_and_full_brick
  coordinates_outside_the_grid_are_rejected identical_subtrees_are_stored_once
  large_input_is_deterministic_across_thread_counts concurrent_queries_on_one_reader_agree
  morton_ordered_input_gives_the_same_file)

svdag_unit_test(test_api_conventions
  options_without_struct_size_are_refused null_options_mean_the_defaults
  structs_from_a_later_header_are_handled every_enum_value_has_a_name
  library_and_format_versions_are_kept_apart write_memory_reports_an_error
  contains_and_contains_batch_give_the_same_answers builder_levels_match_the_written_file
  options_copy_in_applies_the_growable_rule)

svdag_unit_test(test_validate_report
  a_valid_file_has_no_findings every_independent_problem_is_reported
  a_broken_level_reports_what_it_blocks what_readers_accept_gives_warnings
  the_callback_can_stop_the_report a_broken_frame_gives_one_error
  a_broken_part_table_is_reported_once)
target_link_libraries(test_validate_report PRIVATE svdag_file_patch)

# What small hostile files can make a reader hold, and what opening costs.
# The files (hostile_files.c) are compiled into the two programs of this
# folder that use them.
svdag_unit_test(test_memory_bounds
  four_gib_of_streams_in_133_kb_cost_nothing_until_refused
  a_metadata_bomb_is_refused_before_decoding the_expansion_bound_can_be_raised
  concurrent_first_use_decodes_once opening_a_compressed_file_peaks_near_its_decoded_size)
target_sources(test_memory_bounds PRIVATE hostile_files.c)
target_link_libraries(test_memory_bounds PRIVATE svdag_file_patch PkgConfig::ZSTD)
# Writes them out for the command-line tests: make_hostile_files DIR
add_executable(make_hostile_files make_hostile_files.c hostile_files.c)
target_link_libraries(make_hostile_files PRIVATE svdag_file_patch svdag_malformed PkgConfig::ZSTD)
target_compile_options(make_hostile_files PRIVATE ${SVDAG_WARNINGS})

svdag_unit_test(test_file_io
  non_regular_files_are_refused_at_once a_file_rewritten_after_open_changes_no_answer
  a_mapped_file_replaced_by_rename_keeps_its_answers writes_leave_the_umask_alone)

svdag_unit_test(test_builder_rules
  invalid_utf8_metadata_is_refused the_part_after_65536_is_refused
  the_metadata_entry_after_65536_is_refused undefined_enum_values_are_refused
  undefined_section_codecs_are_refused)
target_link_libraries(test_builder_rules PRIVATE svdag_file_patch)

svdag_unit_test(test_streaming
  prefix_reader_grows_level_by_level prefix_reader_handles_zstd_sections
  prefix_of_first_levels_reports_their_depth)

# Quad-linear sampling (spec 9.8); the shared .vox model's case where the
# importer is built.
set(SVDAG_FILTER_TESTS worked_example_gives_the_spec_numbers
  fast_path_equals_naive_and_reference_on_a_procedural_scene
  an_isolated_voxel_returns_its_own_colour border_coarsest_level_and_lod_clamps
  a_file_without_lod_colours_samples_level_0_only bad_input_is_refused_before_anything_is_written)
if(TARGET svdag_vox)
  svdag_unit_test(test_filter ${SVDAG_FILTER_TESTS}
    fast_path_equals_naive_and_reference_on_a_shared_vox_model)
  target_link_libraries(test_filter PRIVATE svdag_vox)
  target_compile_definitions(test_filter PRIVATE SVDAG_TEST_WITH_VOX)
  set_tests_properties(unit.filter.fast_path_equals_naive_and_reference_on_a_shared_vox_model
    PROPERTIES SKIP_RETURN_CODE 77)
else()
  svdag_unit_test(test_filter ${SVDAG_FILTER_TESTS})
endif()

if(TARGET svdag_vox)
  svdag_unit_test(test_real_vox every_shared_vox_file_matches_the_reference)
  target_link_libraries(test_real_vox PRIVATE svdag_vox)
  set_tests_properties(unit.real_vox.every_shared_vox_file_matches_the_reference
    PROPERTIES SKIP_RETURN_CODE 77)
endif()

# Malformed input: truncations, corruptions, one malicious file per rule.
svdag_unit_test(test_malformed
  base_files_open_and_validate solid_cube_with_overflow_counters_answers_queries
  every_truncation_is_rejected streamed_prefixes_are_incomplete_until_the_last_byte
  every_single_byte_corruption_is_detected every_allocation_failure_is_reported_cleanly
  streaming_prefix_reader_rejects_the_same_files appending_after_an_error_keeps_failing
  fuzz_seed_corpus_files_open)
target_link_libraries(test_malformed PRIVATE svdag_malformed)
# Every malicious file is its own test; the names come from the table of
# the catalogue, so a new case is registered by writing it.
set(svdag_catalogue ${PROJECT_SOURCE_DIR}/conformance/catalogue/malformed_catalogue.c)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${svdag_catalogue})
file(STRINGS ${svdag_catalogue} svdag_malicious_cases REGEX "^    {\\.name = \"[a-z0-9_]+\",")
foreach(match IN LISTS svdag_malicious_cases)
  string(REGEX REPLACE "^    {\\.name = \"([a-z0-9_]+)\",.*$" "\\1" case "${match}")
  add_test(NAME unit.malformed.${case} COMMAND test_malformed ${case})
endforeach()

# Regenerates the fuzz seeds: make_fuzz_seeds fuzz/corpus/fuzz_reader
add_executable(make_fuzz_seeds make_fuzz_seeds.c)
target_link_libraries(make_fuzz_seeds PRIVATE svdag_file_patch svdag)
target_compile_options(make_fuzz_seeds PRIVATE ${SVDAG_WARNINGS})

# The experimental query index and accessor against the plain queries.
svdag_unit_test(test_query_index
  index_matches_plain_queries_in_every_mode table_size_follows_the_budget
  index_needs_every_level_and_a_valid_part)

# The same on the real voxel sets of ../shared/data/vox.
if(TARGET svdag_vox)
  svdag_unit_test(test_query_real accessor_and_batches_match_the_reader_on_shared_vox_scenes)
  target_link_libraries(test_query_real PRIVATE svdag_vox)
  set_tests_properties(unit.query_real.accessor_and_batches_match_the_reader_on_shared_vox_scenes
    PROPERTIES SKIP_RETURN_CODE 77)
endif()

# The streaming build of Morton-ordered input against the sorting build.
svdag_unit_test(test_stream_build
  ordered_input_builds_the_same_file_in_every_mode broken_order_falls_back_to_the_sorting_build
  order_break_at_every_batch_fill)

# The occupancy-coded transport form of the geometry.
svdag_unit_test(test_transport
  transport_opens_to_the_same_dag_in_every_mode transport_streams_and_completes_with_the_last_level
  damaged_transport_bytes_fail_cleanly validation_skips_coded_levels_without_a_part_table
  transport_open_peak_is_bounded transport_memory_used_is_the_rebuilt_dag
  expanding_a_prefix_before_its_stream_gives_a_file_readers_accept)
target_link_libraries(test_transport PRIVATE svdag_file_patch)

# A valid file of a few KB holding up to 2^63 voxels, for the tests of the
# tools that expand a DAG (tests/cli, tests/openvdb).
add_executable(make_solid_cube make_solid_cube.c)
target_link_libraries(make_solid_cube PRIVATE svdag_file_patch svdag)
target_compile_options(make_solid_cube PRIVATE ${SVDAG_WARNINGS})

# The reader of svdag_reader_open_file beside open_memory's (unknown
# sections kept, zstd windows, validation beside a lazy decode).
svdag_unit_test(test_file_reader
  reencode_of_a_file_reader_keeps_unknown_sections_and_zstd
  a_long_window_zstd_section_opens_from_a_file_as_from_memory
  validation_beside_a_first_use_on_another_thread
  a_stream_behind_a_skipped_chunk_index_is_listed_not_decodable
  a_prefix_tells_an_unreadable_stream_from_one_to_come)
target_link_libraries(test_file_reader PRIVATE svdag_file_patch svdag_malformed)
