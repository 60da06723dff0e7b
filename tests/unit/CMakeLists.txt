find_package(Threads REQUIRED)
add_library(svdag_test_util STATIC test_util.c reference.c)
target_link_libraries(svdag_test_util PUBLIC svdag)
target_compile_options(svdag_test_util PRIVATE ${SVDAG_WARNINGS})

# One executable per area; each test function is its own CTest test.
function(svdag_unit_test name)
  add_executable(${name} ${name}.c)
  target_link_libraries(${name} PRIVATE svdag_test_util svdag m Threads::Threads)
  target_compile_options(${name} PRIVATE ${SVDAG_WARNINGS})
  target_compile_definitions(${name} PRIVATE
    SVDAG_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    SVDAG_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
  foreach(case ${ARGN})
    add_test(NAME ${name}.${case} COMMAND ${name} ${case})
  endforeach()
endfunction()

svdag_unit_test(test_builder_queries
  builder_matches_reference_in_every_mode single_voxel_and_full_brick
  coordinates_outside_the_grid_are_rejected identical_subtrees_are_stored_once
  large_input_is_deterministic_across_thread_counts concurrent_queries_on_one_reader_agree
  morton_ordered_input_gives_the_same_file)

svdag_unit_test(test_streaming
  prefix_reader_grows_level_by_level prefix_reader_handles_zstd_sections
  prefix_of_first_levels_reports_their_depth)

if(TARGET svdag_vox)
  svdag_unit_test(test_real_vox every_shared_vox_file_matches_the_reference)
  target_link_libraries(test_real_vox PRIVATE svdag_vox)
  set_tests_properties(test_real_vox.every_shared_vox_file_matches_the_reference
    PROPERTIES SKIP_RETURN_CODE 77)
endif()

# Malformed input: truncations, corruptions, one malicious file per rule.
svdag_unit_test(test_malformed
  base_files_open_and_validate solid_cube_with_overflow_counters_answers_queries
  every_truncation_is_rejected streamed_prefixes_are_incomplete_until_the_last_byte
  every_single_byte_corruption_is_detected every_allocation_failure_is_reported_cleanly
  streaming_prefix_reader_rejects_the_same_files appending_after_an_error_keeps_failing
  fuzz_seed_corpus_files_open)
target_sources(test_malformed PRIVATE file_patch.c)
# Every malicious file is its own test; the names come from the
# MALICIOUS_CASES list in the source, so a new case is registered by
# writing it.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS test_malformed.c)
# (Matched in the whole text: the lines end in backslashes, which would
# escape the separators of a per-line CMake list.)
file(READ test_malformed.c svdag_malformed_source)
string(REGEX MATCHALL "\n +X\\([a-z0-9_]+," svdag_malicious_cases "${svdag_malformed_source}")
foreach(match IN LISTS svdag_malicious_cases)
  string(REGEX REPLACE "^\n +X\\(([a-z0-9_]+),$" "\\1" case "${match}")
  add_test(NAME test_malformed.${case} COMMAND test_malformed ${case})
endforeach()

# Regenerates the fuzz seeds: make_fuzz_seeds fuzz/corpus/fuzz_reader
add_executable(make_fuzz_seeds make_fuzz_seeds.c file_patch.c)
target_link_libraries(make_fuzz_seeds PRIVATE svdag)
target_compile_options(make_fuzz_seeds PRIVATE ${SVDAG_WARNINGS})

# The experimental query index and accessor against the plain queries.
svdag_unit_test(test_query_index
  index_matches_plain_queries_in_every_mode table_size_follows_the_budget
  index_needs_every_level_and_a_valid_part)

# The streaming build of Morton-ordered input against the sorting build.
svdag_unit_test(test_stream_build
  ordered_input_builds_the_same_file_in_every_mode broken_order_falls_back_to_the_sorting_build)

# The occupancy-coded transport form of the geometry.
svdag_unit_test(test_transport
  transport_opens_to_the_same_dag_in_every_mode transport_streams_and_completes_with_the_last_level
  malformed_transport_files_fail_with_their_rule damaged_transport_bytes_fail_cleanly)
target_sources(test_transport PRIVATE file_patch.c)
