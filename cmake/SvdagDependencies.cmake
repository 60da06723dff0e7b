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

# --- mesh importer (converters/mesh) and light fields (converters/sg) ------
set(SVDAG_WITH_MESH FALSE)
set(SVDAG_WITH_SG FALSE)
if(SVDAG_BUILD_MESH)
  find_package(assimp CONFIG QUIET)
  find_package(embree 3 CONFIG QUIET)
  set(missing "")
  if(NOT assimp_FOUND)
    list(APPEND missing Assimp)
  endif()
  if(NOT embree_FOUND)
    list(APPEND missing "Embree 3")
  endif()
  if(NOT SVDAG_STB_INCLUDE_DIR)
    list(APPEND missing stb_image)
  endif()
  if(missing)
    list(JOIN missing ", " missing)
    svdag_part_missing("the mesh importer (svdag voxelize, bake-sg, fit-sg, render-sg; their tests)"
      "${missing}" "${SVDAG_PART_PACKAGES_MESH}" SVDAG_BUILD_MESH)
  else()
    set(SVDAG_WITH_MESH TRUE)
    find_package(OpenEXR 3 CONFIG QUIET)
    if(OpenEXR_FOUND)
      set(SVDAG_WITH_SG TRUE)
    else()
      svdag_part_missing("the light-field baker (svdag bake-sg, fit-sg, render-sg; their tests)"
        "OpenEXR 3" "libopenexr-dev" SVDAG_BUILD_MESH)
    endif()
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
  set(missing "")
  if(NOT TARGET OpenVDB::openvdb)
    list(APPEND missing OpenVDB)
  endif()
  if(NOT TBB_FOUND OR NOT Imath_FOUND)
    list(APPEND missing "TBB or Imath")
  endif()
  if(NOT ZLIB_FOUND)
    list(APPEND missing zlib)
  endif()
  if(NOT BLOSC_FOUND)
    list(APPEND missing blosc)
  endif()
  if(missing)
    list(JOIN missing ", " missing)
    svdag_part_missing("the OpenVDB/NanoVDB converter (svdag convert, its tests, benchmarks and fuzz targets)"
      "${missing}" "${SVDAG_PART_PACKAGES_OPENVDB}" SVDAG_BUILD_OPENVDB)
  else()
    set(SVDAG_WITH_OPENVDB TRUE)
  endif()
endif()

# --- Vulkan decoders (gpu/) and their image output (tools/) ----------------
set(SVDAG_WITH_GPU FALSE)
if(SVDAG_BUILD_GPU)
  find_package(Vulkan QUIET COMPONENTS glslangValidator)
  if(NOT TARGET OpenEXR::OpenEXRCore)
    find_package(OpenEXR 3 CONFIG QUIET)
  endif()
  set(missing "")
  if(NOT Vulkan_FOUND)
    list(APPEND missing "Vulkan with glslangValidator")
  endif()
  if(NOT OpenEXR_FOUND)
    list(APPEND missing "OpenEXR 3")
  endif()
  if(missing)
    list(JOIN missing ", " missing)
    svdag_part_missing("the Vulkan decoders (svdag gpu, the GPU tests and conformance adapter)"
      "${missing}" "${SVDAG_PART_PACKAGES_GPU}" SVDAG_BUILD_GPU)
  else()
    set(SVDAG_WITH_GPU TRUE)
  endif()
endif()
unset(missing)

# --- benchmark baselines (bench/): optional, each benchmark says it is skipped
if(SVDAG_BUILD_BENCH)
  pkg_check_modules(LZMA QUIET IMPORTED_TARGET liblzma)
  find_library(SVDAG_SQUISH_LIBRARY squish)
endif()
