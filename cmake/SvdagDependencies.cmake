# Every third-party lookup of the build, in one place. Included by the
# top-level CMakeLists.txt before any folder, so that the imported targets
# it defines are visible to all of them; no folder looks a dependency up
# again. The installed package (SvdagInstall.cmake, svdagConfig.cmake.in)
# repeats the recipes below for consumers through the SVDAG_DEPS_* lists.
#
# Required by libsvdag itself (configuring fails without them):
#   PkgConfig::ZSTD   zstd (libzstd-dev)
#   Threads::Threads
#
# Heavy optional parts: each is looked up only when its option is ON, and
# when a package is missing the part is left out with one warning that names
# the Debian package to install and the option that turns it off. Then
#   SVDAG_WITH_<PART>   is TRUE when the part is built (MESH, SG, OPENVDB, GPU);
# the folder of a part and its tests, benchmarks and CLI commands are left
# out when it is FALSE (the svdag tool then says how to get them).
#   mesh      assimp::assimp, embree, SVDAG_STB_INCLUDE_DIR (stb, looked up always)
#   sg        (mesh) + OpenEXR::OpenEXR
#   openvdb   OpenVDB::openvdb, TBB::tbb, Imath, ZLIB::ZLIB, PkgConfig::BLOSC
#   gpu       Vulkan::Vulkan, Vulkan::glslangValidator, OpenEXR::OpenEXRCore
# Benchmarks' baselines, optional and silent: PkgConfig::LZMA,
# SVDAG_SQUISH_LIBRARY.
#
# A lookup can be forced to fail to try the degraded build:
# -DCMAKE_DISABLE_FIND_PACKAGE_<Package>=ON (OpenVDB, Vulkan, assimp, embree,
# OpenEXR); scripts/check_degraded_build.sh does that.

find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
# stb (header-only): the mesh importer's and light fields' image readers,
# the benchmarks' image writer.
find_path(SVDAG_STB_INCLUDE_DIR stb/stb_image.h)

# The Debian packages of each optional part (scripts/packages.txt), named by
# the warning below and by the svdag tool's commands of a part left out.
set(SVDAG_PART_PACKAGES_MESH "libassimp-dev libembree-dev libstb-dev")
set(SVDAG_PART_PACKAGES_SG "${SVDAG_PART_PACKAGES_MESH} libopenexr-dev")
set(SVDAG_PART_PACKAGES_OPENVDB "libopenvdb-dev libnanovdb-dev libblosc-dev libboost-iostreams-dev")
set(SVDAG_PART_PACKAGES_GPU "libvulkan-dev glslang-tools mesa-vulkan-drivers libopenexr-dev")

# svdag_part_missing(<PART> <what is missing> <Debian packages> <option>):
# the one line a user reads when a part is left out.
function(svdag_part_missing part what packages option)
  message(WARNING "svdag: ${part} not built: ${what} not found; install ${packages} "
    "(scripts/packages.txt), or configure with -D${option}=OFF to leave it out")
endfunction()

# svdag_part_found(<result> <part> <Debian packages> <option>
#                  <found variable> <name> [<found variable> <name>...]):
# sets <result> TRUE in the caller when every found variable is true, else
# FALSE, after one svdag_part_missing line naming all that is missing.
function(svdag_part_found result part packages option)
  set(missing "")
  set(pairs ${ARGN})
  while(pairs)
    list(POP_FRONT pairs found name)
    if(NOT ${found})
      list(APPEND missing "${name}")
    endif()
  endwhile()
  if(missing)
    list(JOIN missing ", " missing)
    svdag_part_missing("${part}" "${missing}" "${packages}" ${option})
    set(${result} FALSE PARENT_SCOPE)
  else()
    set(${result} TRUE PARENT_SCOPE)
  endif()
endfunction()

# --- mesh importer (converters/mesh) and light fields (converters/sg) ------
set(SVDAG_WITH_MESH FALSE)
set(SVDAG_WITH_SG FALSE)
if(SVDAG_BUILD_MESH)
  find_package(assimp CONFIG QUIET)
  find_package(embree 3 CONFIG QUIET)
  svdag_part_found(SVDAG_WITH_MESH
    "the mesh importer (svdag voxelize, bake-sg, fit-sg, render-sg; their tests)"
    "${SVDAG_PART_PACKAGES_MESH}" SVDAG_BUILD_MESH
    assimp_FOUND Assimp embree_FOUND "Embree 3" SVDAG_STB_INCLUDE_DIR stb_image)
  if(SVDAG_WITH_MESH)
    find_package(OpenEXR 3 CONFIG QUIET)
    svdag_part_found(SVDAG_WITH_SG
      "the light-field baker (svdag bake-sg, fit-sg, render-sg; their tests)"
      "libopenexr-dev" SVDAG_BUILD_MESH OpenEXR_FOUND "OpenEXR 3")
  endif()
endif()

# --- OpenVDB and NanoVDB converters (converters/openvdb) -------------------
# CONFIG packages first, then OpenVDB's own Find module (Debian ships no
# OpenVDB config file): its FindTBB and FindOpenEXR would otherwise shadow
# the CONFIG packages (ENVIRONMENT.md).
set(SVDAG_WITH_OPENVDB FALSE)
set(SVDAG_DEPS_OPENVDB "TBB CONFIG" "Imath CONFIG" "OpenVDB" "ZLIB")
if(SVDAG_BUILD_OPENVDB)
  find_path(SVDAG_OPENVDB_MODULE_DIR FindOpenVDB.cmake
    PATH_SUFFIXES lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/OpenVDB lib/cmake/OpenVDB)
  find_package(TBB CONFIG QUIET)
  find_package(Imath CONFIG QUIET)
  if(SVDAG_OPENVDB_MODULE_DIR AND TBB_FOUND AND Imath_FOUND)
    set(module_path "${CMAKE_MODULE_PATH}")
    list(APPEND CMAKE_MODULE_PATH ${SVDAG_OPENVDB_MODULE_DIR})
    find_package(OpenVDB QUIET)
    set(CMAKE_MODULE_PATH "${module_path}")
    unset(module_path)
  endif()
  find_package(ZLIB QUIET)
  pkg_check_modules(BLOSC QUIET IMPORTED_TARGET blosc)
  if(TARGET OpenVDB::openvdb)
    set(SVDAG_OPENVDB_TARGET_FOUND TRUE)
  endif()
  svdag_part_found(SVDAG_WITH_OPENVDB
    "the OpenVDB/NanoVDB converter (svdag convert, its tests, benchmarks and fuzz targets)"
    "${SVDAG_PART_PACKAGES_OPENVDB}" SVDAG_BUILD_OPENVDB
    SVDAG_OPENVDB_TARGET_FOUND OpenVDB TBB_FOUND TBB Imath_FOUND Imath ZLIB_FOUND zlib
    BLOSC_FOUND blosc)
endif()

# --- Vulkan decoders (gpu/) and their image output (tools/) ----------------
set(SVDAG_WITH_GPU FALSE)
if(SVDAG_BUILD_GPU)
  find_package(Vulkan QUIET COMPONENTS glslangValidator)
  if(NOT TARGET OpenEXR::OpenEXRCore)
    find_package(OpenEXR 3 CONFIG QUIET)
  endif()
  svdag_part_found(SVDAG_WITH_GPU
    "the Vulkan decoders (svdag gpu, the GPU tests and conformance adapter)"
    "${SVDAG_PART_PACKAGES_GPU}" SVDAG_BUILD_GPU
    Vulkan_FOUND "Vulkan with glslangValidator" OpenEXR_FOUND "OpenEXR 3")
endif()

# --- benchmark baselines (bench/): optional, each benchmark says it is skipped
if(SVDAG_BUILD_BENCH)
  pkg_check_modules(LZMA QUIET IMPORTED_TARGET liblzma)
  find_library(SVDAG_SQUISH_LIBRARY squish)
endif()
