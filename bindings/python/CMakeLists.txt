# The Python extension svdag._svdag, built by scikit-build-core from
# `pip install ./bindings/python`, `python -m build bindings/python` or the
# sdist. libsvdag and the OpenVDB converter are compiled here from sources,
# as static libraries linked into the module: no prior CMake build or
# installed libsvdag is needed.
cmake_minimum_required(VERSION 3.20)
project(svdag_python LANGUAGES C CXX)

option(SVDAG_PYTHON_OPENVDB "Link the OpenVDB converter (svdag.convert and friends)" ON)
option(SVDAG_WERROR "Treat warnings as errors" OFF)

find_package(Python 3.8 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(nanobind CONFIG REQUIRED)

# The repository's own build, reduced to the libraries. Normal variables
# override its option() defaults (policy CMP0077); EXCLUDE_FROM_ALL builds
# only what the module links, and its install rules are left out of the
# wheel by installing only the "python" component (pyproject.toml).
#
# In the repository the sources are two folders up; the sdist carries the
# parts the module needs (the top CMakeLists.txt, cmake/, libsvdag/,
# converters/vox and converters/openvdb: sdist.force-include in
# pyproject.toml) in svdag-src/, so that it builds on its own.
# SVDAG_SOURCE_DIR can point at another checkout.
if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/svdag-src/CMakeLists.txt")
  set(svdag_default_source "${CMAKE_CURRENT_SOURCE_DIR}/svdag-src")
else()
  get_filename_component(svdag_default_source "${CMAKE_CURRENT_SOURCE_DIR}/../.." ABSOLUTE)
endif()
set(SVDAG_SOURCE_DIR "${svdag_default_source}" CACHE PATH
  "The svdag sources (the repository root, or svdag-src/ in the sdist)")
if(NOT EXISTS "${SVDAG_SOURCE_DIR}/libsvdag/include/svdag.h")
  message(FATAL_ERROR "svdag python: no libsvdag sources in ${SVDAG_SOURCE_DIR} "
    "(set SVDAG_SOURCE_DIR to the repository root)")
endif()
set(SVDAG_SHARED OFF)
set(SVDAG_BUILD_TESTS OFF)
set(SVDAG_BUILD_TOOLS OFF)
set(SVDAG_BUILD_BENCH OFF)
set(SVDAG_BUILD_FUZZ OFF)
set(SVDAG_BUILD_MESH OFF)
set(SVDAG_BUILD_GPU OFF)
set(SVDAG_BUILD_CONFORMANCE OFF)
set(SVDAG_BUILD_OPENVDB ${SVDAG_PYTHON_OPENVDB})
add_subdirectory(${SVDAG_SOURCE_DIR} svdag EXCLUDE_FROM_ALL)

nanobind_add_module(_svdag NB_STATIC NOMINSIZE
  src/module.cpp
  src/errors.cpp
  src/reader.cpp
  src/builder.cpp
  src/convert.cpp)
target_link_libraries(_svdag PRIVATE svdag::svdag)
# nanobind's headers are not ours to warn about.
if(TARGET nanobind-static)
  set_target_properties(nanobind-static PROPERTIES SYSTEM ON)
endif()
set(svdag_py_warnings -Wall -Wextra -Wpedantic -Wshadow)
if(SVDAG_WERROR)
  list(APPEND svdag_py_warnings -Werror)
endif()
target_compile_options(_svdag PRIVATE ${svdag_py_warnings})
# Reader.reencode wraps the experimental re-encoding API (svdag.h).
target_compile_definitions(_svdag PRIVATE SVDAG_EXPERIMENTAL)

if(SVDAG_PYTHON_OPENVDB AND TARGET svdag_openvdb)
  target_link_libraries(_svdag PRIVATE svdag_openvdb)
  target_compile_definitions(_svdag PRIVATE SVDAG_PYTHON_HAVE_OPENVDB=1)
  message(STATUS "svdag python: OpenVDB conversion enabled")
else()
  message(STATUS "svdag python: OpenVDB conversion not built (SVDAG_PYTHON_OPENVDB=OFF)")
endif()
# Export only PyInit__svdag: a module that links OpenVDB and exports its
# weak template symbols crashes in openvdb::initialize() when libopenvdb
# binds to the module's copies (ENVIRONMENT.md).
target_link_options(_svdag PRIVATE
  "-Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/export.map")
set_property(TARGET _svdag APPEND PROPERTY LINK_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/export.map)

install(TARGETS _svdag LIBRARY DESTINATION svdag COMPONENT python)

# Type stubs of the extension, generated from the built module by
# nanobind's stubgen (the pure-Python part of the package is typed inline).
nanobind_add_stub(_svdag_stub
  MODULE _svdag
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/_svdag.pyi
  PYTHON_PATH $<TARGET_FILE_DIR:_svdag>
  DEPENDS _svdag)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/_svdag.pyi DESTINATION svdag COMPONENT python)
