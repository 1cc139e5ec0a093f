// The parts of the `partgrasp` Python module, one per C++ concept (style.md "Mirror C++ file by
// file"): each registers its classes and functions on the module.
#pragma once

#include <string>

#include <pybind11/pybind11.h>

namespace partgrasp::python {

// Error types and their translation from partgrasp::Error (partgrasp_module.cpp).
void bind_errors(pybind11::module_& m);
// Cloud, load(), project() (cloud_bindings.cpp).
void bind_cloud(pybind11::module_& m);
// Params, Dataset, build_dataset(), load_query(), categorize(), segment()
// (recognition_bindings.cpp).
void bind_recognition(pybind11::module_& m);

// batch(), expand_inputs() (batch_bindings.cpp).
void bind_batch(pybind11::module_& m);

// Raises ValueError (the Python one) with `message`; for argument checks done in the bindings.
[[noreturn]] void raise_value_error(const std::string& message);

}  // namespace partgrasp::python
