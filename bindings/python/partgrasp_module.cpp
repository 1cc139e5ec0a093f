// The `partgrasp` Python module: BiSH-PA part recognition on surfel clouds (architecture.md §8).
//
// Errors: every partgrasp::Error reaches Python as partgrasp.Error or one of its subclasses,
// with the C++ message unchanged. ParseError and InvalidInput are also ValueErrors, so callers
// that only know the standard exceptions can still catch bad input.

#include <exception>
#include <string>

#include <Python.h>
#include <pybind11/pybind11.h>

#include "bindings.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/threads.hpp"
#include "partgrasp/pipeline/version.hpp"

namespace py = pybind11;

namespace partgrasp::python {

void raise_value_error(const std::string& message) {
  throw py::value_error(message);
}

namespace {

// A new exception class partgrasp.<name> deriving from `bases` (a class or a tuple of classes).
py::object make_exception_type(py::module_& m, const char* name, py::handle bases,
                               const char* doc) {
  const std::string qualified = std::string("partgrasp.") + name;
  PyObject* type = PyErr_NewExceptionWithDoc(qualified.c_str(), doc, bases.ptr(), nullptr);
  if (type == nullptr) throw py::error_already_set();
  py::object owned = py::reinterpret_steal<py::object>(type);
  m.attr(name) = owned;
  return owned;
}

// Raises the module's exception class `name` with the message of `error`. The classes are
// looked up on the (already imported) module, so the translator needs no static state.
void raise_as(const char* name, const std::exception& error) {
  py::object type = py::module_::import("partgrasp").attr(name);
  PyErr_SetString(type.ptr(), error.what());
}

void translate_error(std::exception_ptr pending) {
  if (!pending) return;
  try {
    std::rethrow_exception(pending);
  } catch (const ParseError& e) {
    // The instance carries the file and line of the C++ error as attributes.
    py::object type = py::module_::import("partgrasp").attr("ParseError");
    py::object instance = type(e.what());
    instance.attr("file") = e.file();
    instance.attr("line") = e.line();
    PyErr_SetObject(type.ptr(), instance.ptr());
  } catch (const InvalidInput& e) {
    raise_as("InvalidInput", e);
  } catch (const Unavailable& e) {
    raise_as("Unavailable", e);
  } catch (const NoSolution& e) {
    raise_as("NoSolution", e);
  } catch (const Error& e) {
    raise_as("Error", e);
  }
  // Anything else propagates to pybind11's own translators (std::invalid_argument ->
  // ValueError, std::bad_alloc -> MemoryError, ...).
}

}  // namespace

void bind_errors(py::module_& m) {
  const py::object error = make_exception_type(m, "Error", PyExc_Exception,
                                               "Base class of every error raised by partgrasp.");
  const py::tuple error_and_value = py::make_tuple(error, py::handle(PyExc_ValueError));
  make_exception_type(m, "ParseError", error_and_value,
                      "A file is not what its format requires (truncated, bad tokens, wrong "
                      "counts). The message names the file; attributes `file` and `line` (1-based, "
                      "0 when the position is an element index given in the message).");
  make_exception_type(m, "InvalidInput", error_and_value,
                      "Values that parse but are out of range: NaN, negative radii, unknown "
                      "names, empty clouds, mismatched sizes.");
  make_exception_type(m, "Unavailable", error,
                      "A backend or device that cannot run here (no EGL display, no Embree).");
  make_exception_type(m, "NoSolution", error,
                      "The request is valid but has no answer (e.g. no point received a vote).");
  py::register_exception_translator(&translate_error);
}

}  // namespace partgrasp::python

PYBIND11_MODULE(partgrasp, m) {
  namespace pp = partgrasp::python;
  m.doc() =
      "partgrasp: BiSH-PA part recognition (categorisation and part segmentation) of surfel "
      "clouds by projective analysis.";
  pp::bind_errors(m);
  pp::bind_cloud(m);
  pp::bind_recognition(m);
  pp::bind_batch(m);

  m.def(
      "version", [] { return std::string(partgrasp::version()); }, "The partgrasp version string.");
  m.attr("__version__") = std::string(partgrasp::version());
  m.def("set_thread_count", &partgrasp::set_thread_count, py::arg("n"),
        "How many threads parallel work may use for the rest of the process; 0 = all cores. "
        "Results never depend on it. Raises InvalidInput for a negative count.");
  m.def("thread_count", &partgrasp::thread_count,
        "The thread count in force: the last value set, or the number of cores.");
}
