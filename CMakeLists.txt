cmake_minimum_required(VERSION 3.20)
project(svdag VERSION 1.0.0 LANGUAGES C CXX)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
# C++17 only where a dependency is C++ (Assimp, Embree wrappers, OpenVDB, nanobind).
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(SVDAG_WERROR "Treat warnings as errors" OFF)
option(SVDAG_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SVDAG_BUILD_TESTS "Build the tests" ON)
option(SVDAG_BUILD_TOOLS "Build the svdag command-line tool" ON)
option(SVDAG_BUILD_BENCH "Build the benchmarks" ON)
option(SVDAG_BUILD_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
option(SVDAG_SHARED "Build libsvdag as a shared library (OFF: static)" ON)
set(SVDAG_FUZZ_SECONDS 20 CACHE STRING "Seconds each fuzz target runs under ctest")
option(SVDAG_BUILD_MESH "Build the mesh and point-cloud importer (Assimp, Embree)" ON)
option(SVDAG_BUILD_OPENVDB "Build the OpenVDB/NanoVDB converters" ON)
option(SVDAG_BUILD_GPU "Build the Vulkan GPU decoders and runner" ON)
option(SVDAG_BUILD_CONFORMANCE "Register the conformance suite with CTest" ON)

set(SVDAG_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wstrict-prototypes
    -Wmissing-prototypes -Wconversion -Wno-sign-conversion -Wvla)
# The C++ parts wrap third-party C++ headers; -Wconversion there mostly flags
# the dependencies' own templates.
set(SVDAG_CXX_WARNINGS -Wall -Wextra -Wpedantic -Wshadow)
if(SVDAG_WERROR)
  list(APPEND SVDAG_WARNINGS -Werror)
  list(APPEND SVDAG_CXX_WARNINGS -Werror)
endif()
if(SVDAG_SANITIZE OR SVDAG_BUILD_FUZZ)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(SVDAG_BUILD_FUZZ)
  if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "SVDAG_BUILD_FUZZ needs clang (libFuzzer), e.g. CC=clang-14")
  endif()
  # Coverage feedback has to come from the library too, not just the targets.
  add_compile_options(-fsanitize=fuzzer-no-link)
  # Reports inside dependencies' headers that are theirs (fuzz/sanitizer_ignorelist.txt).
  add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-fsanitize-ignorelist=${CMAKE_CURRENT_SOURCE_DIR}/fuzz/sanitizer_ignorelist.txt>)
endif()

# The layering check (tests: layers.depend_only_downward) reads the CMake
# file API's code model of this build folder; the query has to exist before
# generation, which follows this configure step.
file(WRITE ${CMAKE_BINARY_DIR}/.cmake/api/v1/query/codemodel-v2 "")

include(GNUInstallDirs)
option(SVDAG_PKGCONFIG_RPATH
  "svdag.pc's Libs carry -Wl,-rpath to the installed shared libsvdag (OFF for a system package)" ON)
include(cmake/SvdagInstall.cmake)
# Installed programs find an installed shared libsvdag next to them.
file(RELATIVE_PATH SVDAG_BIN_TO_LIB
  "${CMAKE_INSTALL_FULL_BINDIR}" "${CMAKE_INSTALL_FULL_LIBDIR}")
set(CMAKE_INSTALL_RPATH "$ORIGIN/${SVDAG_BIN_TO_LIB}")

# Every dependency lookup (zstd, Assimp, Embree, OpenEXR, OpenVDB, Vulkan...):
# it sets SVDAG_WITH_<PART> for the optional parts whose packages are here.
include(cmake/SvdagDependencies.cmake)

# Only libsvdag follows SVDAG_SHARED; the converters and helpers stay static.
set(BUILD_SHARED_LIBS ${SVDAG_SHARED})
add_subdirectory(libsvdag)
set(BUILD_SHARED_LIBS OFF)
add_subdirectory(converters/vox)
if(SVDAG_WITH_MESH)
  add_subdirectory(converters/mesh)
endif()
if(SVDAG_WITH_SG)
  add_subdirectory(converters/sg)
endif()
if(SVDAG_WITH_OPENVDB)
  add_subdirectory(converters/openvdb)
endif()
if(SVDAG_WITH_GPU)
  add_subdirectory(gpu)
endif()
if(SVDAG_BUILD_TOOLS)
  add_subdirectory(tools)
endif()
if(SVDAG_BUILD_TESTS OR SVDAG_BUILD_FUZZ)
  enable_testing()
  # The malicious-file catalogue, below the tests, the fuzz seeds and the
  # conformance generator that share it.
  add_subdirectory(conformance/catalogue)
endif()
if(SVDAG_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(SVDAG_BUILD_TESTS AND SVDAG_BUILD_CONFORMANCE)
  add_subdirectory(conformance)
endif()
if(SVDAG_BUILD_BENCH AND TARGET svdag_scene)
  add_subdirectory(bench)
elseif(SVDAG_BUILD_BENCH)
  message(STATUS "The benchmarks use the tool layer's scenes: skipped without SVDAG_BUILD_TOOLS")
endif()
if(SVDAG_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
