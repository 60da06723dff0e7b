#!/bin/sh
# Runs the Python adapter with the package the test suite built: the wheel
# that `make test-python` installed into build-python/venv and tested, else
# the project's .venv (a package installed there by hand). Without either,
# `import svdag` fails and the harness counts the adapter as unavailable.
root="$(cd "$(dirname "$0")/../.." && pwd)"
python="$root/build-python/venv/bin/python"
[ -x "$python" ] || python="$root/.venv/bin/python"
exec "$python" "$root/conformance/adapters/python_decoder.py" "$@"
