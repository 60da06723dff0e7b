#include "errors.h"

#include <nanobind/nanobind.h>
#include <nanobind/stl/string.h>

namespace nb = nanobind;

namespace svdag_py {

void check(svdag_result r, const svdag_error *error) {
    if (r == SVDAG_OK) return;
    svdag_failure f{r, "", UINT64_MAX, svdag_result_string(r)};
    if (error && error->result == r) {
        f.rule = error->rule;
        f.offset = error->offset;
        if (error->message[0]) f.message = error->message;
    }
    throw f;
}

void fail(svdag_result r, const std::string &message) {
    throw svdag_failure{r, "", UINT64_MAX, message};
}

void register_error_translator() {
    nb::register_exception_translator([](const std::exception_ptr &p, void *) {
        try {
            std::rethrow_exception(p);
        } catch (const svdag_failure &f) {
            // The classes live in Python so that they carry docstrings and
            // can be subclassed; import on demand (the module is importable
            // on its own, e.g. by stubgen).
            nb::object make = nb::module_::import_("svdag.errors").attr("_from_result");
            nb::object offset = nb::none();
            if (f.offset != UINT64_MAX) offset = nb::int_(f.offset);
            nb::object exc = make(static_cast<int>(f.result), f.rule, offset, f.message);
            PyErr_SetObject(reinterpret_cast<PyObject *>(Py_TYPE(exc.ptr())), exc.ptr());
        }
    });
}

} // namespace svdag_py
