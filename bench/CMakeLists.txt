# Benchmarks: programs that print one stable line per figure. They are not
# tests and are not registered with CTest; bench/run_all.sh runs them and
# rewrites RESULTS.md.
# Their dependencies (zstd, OpenVDB, Assimp, liblzma, libsquish, stb) come
# from cmake/SvdagDependencies.cmake.

# The procedural scenes of `svdag demo` come from the tool layer's library
# (svdag_scene).
add_library(svdag_bench_common STATIC bench_common.c)
target_include_directories(svdag_bench_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(svdag_bench_common PRIVATE ${SVDAG_WARNINGS})
target_compile_definitions(svdag_bench_common PRIVATE _POSIX_C_SOURCE=200809L)
target_link_libraries(svdag_bench_common PUBLIC svdag_scene Threads::Threads m)
if(TARGET svdag_vox)
  target_link_libraries(svdag_bench_common PRIVATE svdag_vox)
  target_compile_definitions(svdag_bench_common PRIVATE BENCH_HAVE_VOX)
endif()

# bench_filter: quad-linear sampling, fast path against naive lookups.
foreach(name bench_build bench_size bench_query scene_check bench_open bench_js_peer bench_filter)
  add_executable(${name} ${name}.c)
  target_compile_options(${name} PRIVATE ${SVDAG_WARNINGS})
  target_compile_definitions(${name} PRIVATE _POSIX_C_SOURCE=200809L)
  target_link_libraries(${name} PRIVATE svdag_bench_common svdag::svdag)
endforeach()
target_link_libraries(bench_size PRIVATE PkgConfig::ZSTD)

# OpenVDB's mesh-to-volume on the shared meshes, the baseline of
# bench/run_mesh.sh (Assimp loads the mesh, as in svdag_mesh).
if(SVDAG_WITH_OPENVDB)
  if(TARGET assimp::assimp)
    add_executable(bench_mesh_openvdb bench_mesh_openvdb.cpp)
    target_compile_options(bench_mesh_openvdb PRIVATE ${SVDAG_CXX_WARNINGS})
    target_link_libraries(bench_mesh_openvdb PRIVATE OpenVDB::openvdb TBB::tbb assimp::assimp)
  else()
    message(STATUS "bench_mesh_openvdb: Assimp missing (SVDAG_BUILD_MESH); not built")
  endif()
endif()

# svdag against OpenVDB and NanoVDB on the same voxel sets: queries,
# builds, sizes (bench/run_peers.sh); xz for the generic-coder size baseline.
if(SVDAG_WITH_OPENVDB)
  if(TARGET PkgConfig::LZMA)
    add_executable(bench_peers bench_peers.cpp)
    target_compile_options(bench_peers PRIVATE ${SVDAG_CXX_WARNINGS})
    target_link_libraries(bench_peers PRIVATE svdag::svdag OpenVDB::openvdb TBB::tbb
                          PkgConfig::ZSTD PkgConfig::LZMA)
  else()
    message(STATUS "bench_peers: liblzma missing (liblzma-dev); not built")
  endif()
endif()

# Colour codecs: rate, PSNR, encode/decode throughput, LOD cost
# (bench/run_codecs.sh).
add_executable(bench_codecs bench_codecs.c)
target_compile_options(bench_codecs PRIVATE ${SVDAG_WARNINGS})
target_compile_definitions(bench_codecs PRIVATE _POSIX_C_SOURCE=200809L)
target_link_libraries(bench_codecs PRIVATE svdag_bench_common svdag::svdag m)

# Colour-codec rate-distortion benchmark (run_colors.sh): BC1 through
# libsquish (C++, hence one C++ file), ASTC through the astcenc CLI at run
# time, stb for the TGA images handed to it.
if(SVDAG_SQUISH_LIBRARY AND SVDAG_STB_INCLUDE_DIR)
  # stb is third-party code: bench_stb.c builds it without our warnings.
  add_executable(bench_colors bench_colors.c bench_squish.cpp bench_stb.c)
  set_source_files_properties(bench_colors.c PROPERTIES COMPILE_OPTIONS "${SVDAG_WARNINGS}")
  set_source_files_properties(bench_squish.cpp PROPERTIES COMPILE_OPTIONS "${SVDAG_CXX_WARNINGS}")
  target_compile_definitions(bench_colors PRIVATE _POSIX_C_SOURCE=200809L)
  target_include_directories(bench_colors PRIVATE ${SVDAG_STB_INCLUDE_DIR})
  target_link_libraries(bench_colors PRIVATE svdag_bench_common svdag::svdag
    PkgConfig::ZSTD ${SVDAG_SQUISH_LIBRARY} m)
endif()

# OpenVDB/NanoVDB comparison (bench/run_openvdb.sh).
if(TARGET svdag_openvdb)
  add_executable(bench_openvdb bench_openvdb.cpp)
  target_compile_options(bench_openvdb PRIVATE ${SVDAG_CXX_WARNINGS})
  # The conversions run through the `svdag` tool (SVDAG_TOOL): linking
  # svdag_openvdb (hidden-visibility OpenVDB templates) into an executable
  # that compiles OpenVDB templates itself makes openvdb::initialize() crash.
  target_link_libraries(bench_openvdb PRIVATE svdag::svdag OpenVDB::openvdb
                        ZLIB::ZLIB PkgConfig::BLOSC)
  # The library call timed in its own process (bench_openvdb runs it).
  add_executable(bench_vdb_convert bench_vdb_convert.c)
  target_compile_options(bench_vdb_convert PRIVATE ${SVDAG_WARNINGS})
  target_compile_definitions(bench_vdb_convert PRIVATE _POSIX_C_SOURCE=200809L)
  target_link_libraries(bench_vdb_convert PRIVATE svdag_openvdb svdag::svdag)
  set_target_properties(bench_vdb_convert PROPERTIES LINKER_LANGUAGE CXX)
endif()

# What merging part DAGs saves against one DAG per part (run_mesh_parts.sh).
if(TARGET svdag_mesh)
  add_executable(bench_mesh_parts bench_mesh_parts.c)
  target_compile_options(bench_mesh_parts PRIVATE ${SVDAG_WARNINGS})
  target_link_libraries(bench_mesh_parts PRIVATE svdag_mesh svdag::svdag)
endif()

# The Vulkan decoders against the C reference (run_gpu.sh).
if(TARGET svdag_gpu AND TARGET svdag_gpu_output)
  add_executable(bench_gpu bench_gpu.c)
  target_compile_options(bench_gpu PRIVATE ${SVDAG_WARNINGS})
  target_compile_definitions(bench_gpu PRIVATE _POSIX_C_SOURCE=200809L)
  target_link_libraries(bench_gpu PRIVATE svdag_gpu_output svdag_gpu svdag::svdag m)
endif()

# Spherical-Gaussian light fields (bench/run_sg.sh): bake, fit against the
# fixed-SG and SH baselines at equal bytes, filterability, quantization,
# side-file codecs; and the evaluation throughput, C against Vulkan.
if(TARGET svdag_sg)
  add_executable(bench_sg bench_sg.c)
  target_compile_options(bench_sg PRIVATE ${SVDAG_WARNINGS})
  target_compile_definitions(bench_sg PRIVATE _POSIX_C_SOURCE=200809L)
  target_link_libraries(bench_sg PRIVATE svdag_sg svdag::svdag m)
  if(TARGET svdag_gpu)
    add_executable(bench_sg_gpu bench_sg_gpu.c)
    target_compile_options(bench_sg_gpu PRIVATE ${SVDAG_WARNINGS})
    target_compile_definitions(bench_sg_gpu PRIVATE _POSIX_C_SOURCE=200809L)
    target_link_libraries(bench_sg_gpu PRIVATE svdag_gpu svdag_sg svdag::svdag m)
  endif()
endif()
