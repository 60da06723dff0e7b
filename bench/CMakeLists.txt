# Benchmarks: programs that print one stable line per figure. They are not
# tests and are not registered with CTest; bench/run_all.sh runs them and
# rewrites RESULTS.md.
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(BENCH_ZSTD REQUIRED IMPORTED_TARGET libzstd)

# The procedural scene generator lives with the tool (svdag demo); the
# benchmarks link the same source.
add_library(svdag_bench_common STATIC
  bench_common.c
  ${PROJECT_SOURCE_DIR}/tools/scene_procedural.c)
target_include_directories(svdag_bench_common PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/tools)
target_compile_options(svdag_bench_common PRIVATE ${SVDAG_WARNINGS})
target_compile_definitions(svdag_bench_common PRIVATE _POSIX_C_SOURCE=200809L)
target_link_libraries(svdag_bench_common PUBLIC Threads::Threads m)
if(TARGET svdag_vox)
  target_link_libraries(svdag_bench_common PRIVATE svdag_vox)
  target_compile_definitions(svdag_bench_common PRIVATE BENCH_HAVE_VOX)
endif()

foreach(name bench_build bench_size bench_query scene_check)
  add_executable(${name} ${name}.c)
  target_compile_options(${name} PRIVATE ${SVDAG_WARNINGS})
  target_compile_definitions(${name} PRIVATE _POSIX_C_SOURCE=200809L)
  target_link_libraries(${name} PRIVATE svdag_bench_common svdag::svdag)
endforeach()
target_link_libraries(bench_size PRIVATE PkgConfig::BENCH_ZSTD)
