#pragma once

// Shared pieces of the Python module framegraph._framegraph (docs/python.md): the exception
// classes that carry the contract's codes, the edge conventions for times, and the binders of
// each part (local execution, numpy conversions and algebra, the DDS client).

#include <string>
#include <string_view>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "framegraph/core/result.h"
#include "framegraph/core/rigid_transform.h"
#include "framegraph/core/time.h"

namespace framegraph::python {

namespace py = pybind11;

/// Releases the GIL for its scope, like py::gil_scoped_release, except at interpreter exit: a
/// thread other than the main one (e.g. a daemon thread blocked in a lookup) that ends its wait
/// once Python is finalizing never takes the GIL back but parks until the process ends. Taking it
/// would make CPython end the thread with pthread_exit, whose forced unwind through this module's
/// noexcept destructors calls std::terminate.
class ReleaseGil {
 public:
  ReleaseGil();
  ~ReleaseGil();
  ReleaseGil(const ReleaseGil&) = delete;
  ReleaseGil& operator=(const ReleaseGil&) = delete;

 private:
  PyThreadState* state_;
};
/// Records the calling thread as the main one (at import).
void RecordMainThread();
/// Called by the atexit hook (main thread, GIL held) before anything else it does. From then on
/// every ReleaseGil on another thread parks instead of taking the GIL back; threads already
/// waiting for the GIL get it first, while this waits (bounded) with the GIL released. Without
/// that wait, such a thread would still be blocked in PyEval_RestoreThread when finalization
/// starts and CPython would end it with pthread_exit, a forced unwind through ~ReleaseGil.
void CloseTheGilGate();

/// Creates framegraph.Error and its subclasses in `m` (one per contract code).
void DefineExceptions(py::module_& m);

/// Raises the exception class of `error.code` with the error's message; the instance carries
/// `.code` ("LOOKUP", ...), `.message` and `.detail` ("past" | "future" | "no_data" | None).
/// Precondition: the GIL is held.
[[noreturn]] void Raise(const core::Error& error);
/// Raise(InvalidArgument(message)).
[[noreturn]] void RaiseInvalidArgument(std::string message);

/// Returns the value of `result`, or raises its error.
template <typename T>
T Take(core::Result<T> result) {
  if (!result.ok()) Raise(result.error());
  return std::move(result).value();
}

/// A time from Python, at the edge's convention: None or 0 mean "latest" (kTimeZero); otherwise
/// seconds since 1970 (a float or an int), checked as the JSON contract checks a time (finite,
/// not negative, within what the DDS wire carries), with `field` naming it in the error.
core::TimePoint TimeArgument(const py::object& seconds, std::string_view field);
/// A time to Python: seconds since 1970 as a float.
double TimeToPython(core::TimePoint t);
/// A timeout in seconds (None: `fallback`), finite and not negative.
core::Duration TimeoutArgument(const py::object& seconds, core::Duration fallback);

/// A result class with .translation (3,), .quaternion (w, x, y, z), .matrix (4×4) and .stamp.
struct StampedPose {
  core::RigidTransform X;
  core::TimePoint stamp{};
  std::string target;
  std::string source;
};

void BindLocal(py::module_& m);
void BindArrays(py::module_& m);
void BindClient(py::module_& m);
/// The StampedPose class (framegraph.Transform).
void BindTransform(py::module_& m);

}  // namespace framegraph::python
