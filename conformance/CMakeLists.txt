# The conformance suite (conformance/README.md): a vector generator, a
# harness that drives any decoder through PROTOCOL.md, and the adapters of
# this project's decoders. CTest generates the vectors into the build tree
# and runs the harness on each decoder present.

# What the C adapters share: the query file, the tokens, the answers.
add_library(svdag_conformance_protocol STATIC adapters/protocol.c)
target_include_directories(svdag_conformance_protocol PUBLIC adapters)
target_link_libraries(svdag_conformance_protocol PUBLIC svdag)
target_compile_options(svdag_conformance_protocol PRIVATE ${SVDAG_WARNINGS})

# The reference decoder speaking the protocol.
add_executable(ref_decoder adapters/ref_decoder.c)
target_link_libraries(ref_decoder PRIVATE svdag_conformance_protocol svdag)
target_compile_options(ref_decoder PRIVATE ${SVDAG_WARNINGS})

# The GLSL decoders through Vulkan speaking the protocol (adapters/vulkan.sh
# runs it on lavapipe under the validation layer).
if(TARGET svdag_gpu)
  add_executable(vulkan_decoder adapters/vulkan_decoder.c)
  target_link_libraries(vulkan_decoder PRIVATE svdag_conformance_protocol svdag_gpu svdag)
  target_compile_options(vulkan_decoder PRIVATE ${SVDAG_WARNINGS})
endif()

# The C half of the generator: builds files through the public API and
# writes the malicious files of the catalogue (catalogue/, svdag_malformed).
add_executable(gen_vectors tools/gen_vectors.c)
target_link_libraries(gen_vectors PRIVATE svdag_conformance_protocol svdag_malformed svdag_file_patch
  svdag PkgConfig::ZSTD m)
target_compile_options(gen_vectors PRIVATE ${SVDAG_WARNINGS})
target_compile_definitions(gen_vectors PRIVATE SVDAG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
if(TARGET svdag_vox)
  target_link_libraries(gen_vectors PRIVATE svdag_vox)
  target_compile_definitions(gen_vectors PRIVATE SVDAG_CONFORMANCE_HAVE_VOX)
endif()

find_program(SVDAG_CONFORMANCE_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT SVDAG_CONFORMANCE_PYTHON)
  find_program(SVDAG_CONFORMANCE_PYTHON NAMES python3)
endif()
if(NOT SVDAG_CONFORMANCE_PYTHON)
  message(STATUS "conformance: no python3, the suite is not registered with CTest")
  return()
endif()

set(vectors ${CMAKE_CURRENT_BINARY_DIR}/vectors)
set(results ${CMAKE_CURRENT_BINARY_DIR}/results)
file(MAKE_DIRECTORY ${results})
set(harness ${SVDAG_CONFORMANCE_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/harness.py --vectors ${vectors})
# The svdag tool makes the vectors of real data and of the colour codecs;
# without it those are reported as not generated.
if(TARGET svdag_tool)
  set(svdag_tool_args --svdag $<TARGET_FILE:svdag_tool>)
else()
  set(svdag_tool_args)
endif()

add_test(NAME conformance.generate
  COMMAND ${SVDAG_CONFORMANCE_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/generate.py
          --out ${vectors} --gen $<TARGET_FILE:gen_vectors>
          --reference $<TARGET_FILE:ref_decoder>
          ${svdag_tool_args}
          --data ${PROJECT_SOURCE_DIR}/../shared/data)
set_tests_properties(conformance.generate PROPERTIES FIXTURES_SETUP conformance_vectors)

add_test(NAME conformance.reference
  COMMAND ${harness} --adapter $<TARGET_FILE:ref_decoder> --json ${results}/reference.json)
set_tests_properties(conformance.reference PROPERTIES FIXTURES_REQUIRED conformance_vectors)

# The harness itself: broken decoders it must fail, and decoders that differ
# from the reference only where the spec allows (another rule, another
# order, streams checked late, fewer profiles) that it must pass.
add_test(NAME conformance.harness
  COMMAND ${SVDAG_CONFORMANCE_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_harness.py
          --vectors ${vectors} --reference $<TARGET_FILE:ref_decoder> --work ${results}/harness)
set_tests_properties(conformance.harness PROPERTIES FIXTURES_REQUIRED conformance_vectors)

# The per-rule coverage report (text on stdout, JSON and HTML beside the
# results); fails on a MUST rule without its vectors.
add_test(NAME conformance.coverage
  COMMAND ${SVDAG_CONFORMANCE_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_coverage.py
          --root ${PROJECT_SOURCE_DIR} --vectors ${vectors} --list
          --json ${results}/coverage.json --html ${results}/coverage.html)
set_tests_properties(conformance.coverage PROPERTIES FIXTURES_REQUIRED conformance_vectors)

# The rule checker the negative vectors' answers come from, on what the
# spec states itself.
add_test(NAME conformance.rulecheck
  COMMAND ${SVDAG_CONFORMANCE_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_rulecheck.py)

# The Python and Vulkan adapters start a process per vector (about 0.2-1 s
# each), so every vector runs in the Release build and the sanitizer build,
# which is several times slower, runs a sample of every profile combination.
# The README gives the commands for all vectors.
if(SVDAG_SANITIZE)
  set(python_sample --per-signature 3)
  set(vulkan_sample --per-signature 1)
else()
  set(python_sample)
  set(vulkan_sample)
endif()

# The Python package: the wheel `make test-python` built and tested (kept in
# build-python/venv), else one installed into the project's .venv; skips
# with 77 when `import svdag` fails.
add_test(NAME conformance.python
  COMMAND ${harness} --json ${results}/python.json --skip-unavailable ${python_sample}
          --adapter "/bin/sh ${CMAKE_CURRENT_SOURCE_DIR}/adapters/python_decoder.sh")
set_tests_properties(conformance.python PROPERTIES
  FIXTURES_REQUIRED conformance_vectors SKIP_RETURN_CODE 77)

# The Vulkan decoders (adapters/vulkan.*, written by the GPU work) on
# lavapipe with the validation layer; skipped with 77 when no Vulkan device
# is present, not added when the GPU part is not built.
if(TARGET vulkan_decoder)
  add_test(NAME conformance.vulkan
    COMMAND ${harness} --json ${results}/vulkan.json --skip-unavailable ${vulkan_sample}
            --adapter-glob "${CMAKE_CURRENT_SOURCE_DIR}/adapters/vulkan.*"
            --env SVDAG_BUILD_DIR=${PROJECT_BINARY_DIR})
  set_tests_properties(conformance.vulkan PROPERTIES
    FIXTURES_REQUIRED conformance_vectors SKIP_RETURN_CODE 77
    ENVIRONMENT "VK_DRIVER_FILES=/usr/share/vulkan/icd.d/lvp_icd.x86_64.json;VK_ICD_FILENAMES=/usr/share/vulkan/icd.d/lvp_icd.x86_64.json")
endif()
