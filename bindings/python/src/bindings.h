// The parts of the _svdag extension module, one bind_* function per file.
#pragma once

#include <nanobind/nanobind.h>

namespace svdag_py {

void bind_reader(nanobind::module_ &m);
void bind_builder(nanobind::module_ &m);
void bind_convert(nanobind::module_ &m);

} // namespace svdag_py
