// C result codes to Python exceptions. Every failing libsvdag call becomes
// an svdag_failure carrying the C result, the spec rule and the byte offset;
// the translator registered in module.cpp turns it into the svdag.Error
// subclass for that result (svdag/errors.py holds the classes, one per code).
#pragma once

#include <svdag.h>

#include <cstdint>
#include <string>

namespace svdag_py {

struct svdag_failure {
    svdag_result result;
    std::string rule;
    uint64_t offset; // UINT64_MAX: none
    std::string message;
};

// Throws svdag_failure when r is not SVDAG_OK. error, when given, supplies
// the rule, offset and message (libsvdag fills it on every failure).
void check(svdag_result r, const svdag_error *error = nullptr);
// Throws svdag_failure for r with a message of our own.
[[noreturn]] void fail(svdag_result r, const std::string &message);

void register_error_translator();

} // namespace svdag_py
