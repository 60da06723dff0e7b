# The catalogue of malicious files (malformed_catalogue.h): one small data
# table of valid files taken apart and put back together wrongly
# (file_patch.h), each case naming the rule it breaks. The conformance
# generator writes it out as negative vectors; the unit tests and the fuzz
# seeds use the same table, so it sits below both.
add_library(svdag_file_patch STATIC file_patch.c)
target_include_directories(svdag_file_patch PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(svdag_file_patch PUBLIC svdag)
target_compile_options(svdag_file_patch PRIVATE ${SVDAG_WARNINGS})

add_library(svdag_malformed STATIC malformed_catalogue.c)
target_link_libraries(svdag_malformed PUBLIC svdag_file_patch svdag)
target_compile_options(svdag_malformed PRIVATE ${SVDAG_WARNINGS})
