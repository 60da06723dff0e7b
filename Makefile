# The two commands of the README:
#   make demo   builds the svdag tool and writes, validates and summarises a
#               generated 2048^3 colored scene (out/demo.svdag)
#   make test   the Python package (sdist, wheel) and its pytest suite, a Release build with
#               -Werror and its tests (conformance suite included), the tests
#               again under ASan+UBSan, the fuzz targets for a bounded time,
#               and a staged install used by an outside consumer project, and
#               the JavaScript package with its conformance run and the
#               viewer in headless Chromium
# Both install missing Debian packages first (scripts/bootstrap.sh).

SHELL := /bin/bash
JOBS ?= $(shell nproc 2>/dev/null || echo 2)
TEST_JOBS ?= 2
CTEST := ctest --output-on-failure -j$(TEST_JOBS) --no-tests=error --timeout 900

# Pick Ninja only for a fresh build folder: CMake refuses to switch the
# generator of an existing one. The code-model query of the CMake file API
# is placed first so that the first configure answers it (the layering
# check, tests/CMakeLists.txt, reads the answer).
configure = mkdir -p $(1)/.cmake/api/v1/query && touch $(1)/.cmake/api/v1/query/codemodel-v2 && \
	cmake -S . -B $(1) $(if $(wildcard $(1)/CMakeCache.txt),,-G Ninja) $(2)

SYMBOLIZER := $(firstword $(wildcard /usr/lib/llvm-14/bin/llvm-symbolizer))
SANITIZER_ENV := ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 \
	UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
	$(if $(SYMBOLIZER),ASAN_SYMBOLIZER_PATH=$(SYMBOLIZER))

.PHONY: all build demo test bootstrap test-release test-degraded test-python test-js test-asan test-fuzz test-package clean
# The stages share the machine's cores; run them one after another.
.NOTPARALLEL:

all: build

bootstrap:
	@scripts/bootstrap.sh

build: bootstrap
	$(call configure,build,-DCMAKE_BUILD_TYPE=Release)
	cmake --build build -j$(JOBS)

demo: bootstrap
	$(call configure,build,-DCMAKE_BUILD_TYPE=Release)
	cmake --build build -j$(JOBS) --target svdag_tool
	mkdir -p out
	build/tools/svdag demo out/demo.svdag

test: bootstrap test-python test-release test-degraded test-js test-asan test-fuzz test-package
	@echo "make test: all stages passed"

test-release: bootstrap
	@echo "== Release build with -Werror (build/)"
	$(call configure,build,-DCMAKE_BUILD_TYPE=Release -DSVDAG_WERROR=ON)
	cmake --build build -j$(JOBS)
	cd build && $(CTEST)

# A machine without the heavy optional packages (Assimp, OpenVDB, Vulkan),
# their lookups forced to fail: configuring succeeds with one warning per
# part, the tool builds, its CLI tests pass and the commands of the parts
# left out say what to install (scripts/check_degraded_build.sh).
test-degraded: bootstrap
	@echo "== Build without the optional packages (build-degraded/)"
	mkdir -p build-degraded/.cmake/api/v1/query && touch build-degraded/.cmake/api/v1/query/codemodel-v2
	JOBS=$(JOBS) scripts/check_degraded_build.sh build-degraded

# The Python package (bindings/python), built and installed as users get it:
# the build tools come from a venv of Debian's Python (installed once, from
# PyPI); `python -m build` makes the sdist, the wheel is built from the
# unpacked sdist (one compile, its CMake folder in build-python/ reused by
# the next run), installed into a fresh venv in a temporary folder beside
# Debian's numpy and pyopenvdb, and the pytest suite runs against it.
# Nothing is written under bindings/python (scripts/check_python_package.sh).
VENV := .venv
test-python: bootstrap
	@echo "== Python package: sdist, wheel, fresh venv (build-python/, $(VENV)/)"
	test -x $(VENV)/bin/python || /usr/bin/python3 -m venv --system-site-packages $(VENV)
	$(VENV)/bin/python -I -c "import build.__main__, nanobind, pytest, scikit_build_core as s; \
		assert int(s.__version__.split('.')[0]) >= 1" 2>/dev/null || \
		$(VENV)/bin/pip install build nanobind "scikit-build-core>=1.0" pytest
	CMAKE_BUILD_PARALLEL_LEVEL=$(JOBS) scripts/check_python_package.sh $(VENV)/bin/python \
		build-python SVDAG_WERROR=ON

# The JavaScript package (bindings/js): its npm dependencies (installed
# from package-lock.json when it is newer than node_modules), the build
# (tsc, esbuild), its node:test suite, all conformance vectors through its
# adapter, and the viewer in headless Chromium against nginx. It uses the
# svdag tool and the vectors of the Release build.
JS := bindings/js
test-js: bootstrap test-release
	@echo "== JavaScript package and viewer ($(JS))"
	cd $(JS) && { test $(JS_MODULES_STAMP) -nt package-lock.json || npm ci --no-audit --no-fund; }
	cd $(JS) && npm test
	/usr/bin/python3 conformance/harness.py --vectors build/conformance/vectors \
		--adapter "node conformance/adapters/js_decoder.mjs" --json build/conformance/results/js.json
	cd $(JS) && SVDAG=$(CURDIR)/build/tools/svdag npm run test:browser
JS_MODULES_STAMP := node_modules/.package-lock.json

# Benchmarks are not tests; sanitizer builds leave them out. Warnings are
# gated by the Release build: gcc's sanitizer instrumentation adds false
# positives of its own. The OpenVDB converter stays out too: its few
# translation units take over 10 minutes and 5 GB each to compile with
# sanitizers on 2 cores, and the code it wraps is OpenVDB's own reader; its
# tests run in the Release stage.
test-asan: bootstrap
	@echo "== ASan+UBSan build (build-asan/)"
	$(call configure,build-asan,-DCMAKE_BUILD_TYPE=RelWithDebInfo -DSVDAG_SANITIZE=ON \
		-DSVDAG_BUILD_BENCH=OFF -DSVDAG_BUILD_OPENVDB=OFF)
	cmake --build build-asan -j$(JOBS)
	cd build-asan && $(SANITIZER_ENV) $(CTEST)

# The fuzz targets cover libsvdag, the .vox importer, the mesh importer
# (PLY, and glTF/OBJ through Assimp) and the OpenVDB converter (the NanoVDB
# parser, the traversal), built with clang-14 and clang++-14; the GPU runner
# is left out. fuzz/README.md has the targets and the long campaigns.
test-fuzz: bootstrap
	@echo "== libFuzzer targets, clang-14 (build-fuzz/)"
	$(call configure,build-fuzz,-DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14 \
		-DCMAKE_BUILD_TYPE=RelWithDebInfo \
		-DSVDAG_BUILD_FUZZ=ON -DSVDAG_SHARED=OFF -DSVDAG_BUILD_TESTS=OFF \
		-DSVDAG_BUILD_TOOLS=OFF -DSVDAG_BUILD_BENCH=OFF -DSVDAG_BUILD_MESH=ON \
		-DSVDAG_BUILD_OPENVDB=ON -DSVDAG_BUILD_GPU=OFF)
	cmake --build build-fuzz -j$(JOBS)
	cd build-fuzz && $(SANITIZER_ENV) $(CTEST) -L fuzz

# The shared library and every component from build/ (installed from the
# Release build, nothing rebuilt), then a static libsvdag with the .vox
# importer only, where the other components must be reported as absent.
test-package: test-release
	@echo "== installed package, shared libsvdag and its components (build/stage)"
	scripts/check_package.sh build vox mesh openvdb gpu sg
	@echo "== installed package, static libsvdag (build-static/stage)"
	$(call configure,build-static,-DCMAKE_BUILD_TYPE=Release -DSVDAG_SHARED=OFF \
		-DSVDAG_BUILD_TESTS=OFF -DSVDAG_BUILD_TOOLS=OFF -DSVDAG_BUILD_BENCH=OFF \
		-DSVDAG_BUILD_MESH=OFF -DSVDAG_BUILD_OPENVDB=OFF -DSVDAG_BUILD_GPU=OFF)
	cmake --build build-static -j$(JOBS)
	scripts/check_package.sh build-static vox

clean:
	rm -rf build build-asan build-fuzz build-static build-degraded build-python out $(JS)/node_modules $(JS)/dist $(JS)/viewer/dist
