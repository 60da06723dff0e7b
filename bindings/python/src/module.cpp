// svdag._svdag: the compiled core of the svdag package. The public API is
// the Python layer in svdag/ (argument checking, numpy conversions,
// documentation); this module holds the calls into libsvdag, each of the
// long ones running without the GIL.
#include "bindings.h"
#include "errors.h"

#include <svdag.h>

namespace nb = nanobind;
using namespace nb::literals;

NB_MODULE(_svdag, m) {
    m.doc() = "Compiled core of the svdag package (libsvdag bindings).";
    svdag_py::register_error_translator();
    m.def("version", &svdag_version_string, "libsvdag's version string, e.g. '1.0.0'.");
    m.def(
        "result_count", [] { return static_cast<int>(SVDAG_RESULT_COUNT); },
        "Number of svdag_result codes (SVDAG_OK included).");
    m.def(
        "result_string",
        [](int code) { return svdag_result_string(static_cast<svdag_result>(code)); }, "code"_a,
        "libsvdag's name of a result code.");
    m.def(
        "raise_result",
        [](int code, const char *message) {
            svdag_py::fail(static_cast<svdag_result>(code), message);
        },
        "code"_a, "message"_a, "Raises the exception of a result code (for tests).");
    m.def("morton_encode", &svdag_morton_encode, "x"_a, "y"_a, "z"_a);
    svdag_py::bind_reader(m);
    svdag_py::bind_builder(m);
    svdag_py::bind_convert(m);
}
