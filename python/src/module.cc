// framegraph._framegraph: the extension behind the Python package framegraph (docs/python.md).
// This file holds the exception classes, the time conventions and the Transform result class;
// local.cc, arrays.cc and client.cc bind the rest.

#include <atomic>
#include <chrono>
#include <cmath>
#include <string>
#include <thread>

#include <pybind11/eigen.h>

#include "common.h"
#include "framegraph/core/str_cat.h"

namespace framegraph::python {
namespace {

// One class per contract code (docs/batch.md, "Requests and replies"), all under framegraph.Error,
// each also under the builtin exception a Python user would catch for it.
struct ExceptionClasses {
  PyObject* error = nullptr;
  PyObject* lookup = nullptr;
  PyObject* connectivity = nullptr;
  PyObject* extrapolation = nullptr;
  PyObject* invalid_argument = nullptr;
  PyObject* timeout = nullptr;
  PyObject* parse = nullptr;
};
// Module-lifetime references (the module keeps them too); never released, as pybind11's own
// registered exceptions are not.
ExceptionClasses g_exceptions;

PyObject* NewException(py::module_& m, const char* name, const char* doc, py::tuple bases) {
  const std::string qualified = std::string("framegraph.") + name;
  PyObject* cls = PyErr_NewExceptionWithDoc(qualified.c_str(), doc, bases.ptr(), nullptr);
  if (cls == nullptr) throw py::error_already_set();
  m.add_object(name, py::reinterpret_borrow<py::object>(cls));
  return cls;
}

PyObject* ClassOf(core::ErrorCode code) {
  switch (code) {
    case core::ErrorCode::kLookup: return g_exceptions.lookup;
    case core::ErrorCode::kConnectivity: return g_exceptions.connectivity;
    case core::ErrorCode::kExtrapolation: return g_exceptions.extrapolation;
    case core::ErrorCode::kInvalidArgument: return g_exceptions.invalid_argument;
    case core::ErrorCode::kTimeout: return g_exceptions.timeout;
    case core::ErrorCode::kParse: return g_exceptions.parse;
  }
  return g_exceptions.error;
}

std::thread::id g_main_thread;
// The exit gate (CloseTheGilGate): closed at exit; the count is of other threads between asking
// for the GIL back and having it.
std::atomic<bool> g_gate_closed{false};
std::atomic<int> g_reacquiring{0};

}  // namespace

void RecordMainThread() { g_main_thread = std::this_thread::get_id(); }

ReleaseGil::ReleaseGil() : state_(PyEval_SaveThread()) {}

ReleaseGil::~ReleaseGil() {
  if (std::this_thread::get_id() != g_main_thread) {
    // Announce first, then look at the gate (both seq_cst, as CloseTheGilGate sets the gate then
    // reads the count): either this thread sees the gate closed, or the hook waits for it.
    g_reacquiring.fetch_add(1);
    if (g_gate_closed.load() || _Py_IsFinalizing()) {
      g_reacquiring.fetch_sub(1);
      for (;;) std::this_thread::sleep_for(std::chrono::hours(1));
    }
    PyEval_RestoreThread(state_);
    g_reacquiring.fetch_sub(1);
    return;
  }
  PyEval_RestoreThread(state_);
}

void CloseTheGilGate() {
  g_gate_closed.store(true);
  PyThreadState* main = PyEval_SaveThread();
  // Each waiting thread gets the GIL within a switch interval (5 ms) of asking; 2 s is generous.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(2);
  while (g_reacquiring.load() > 0 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  PyEval_RestoreThread(main);
}

void DefineExceptions(py::module_& m) {
  const py::object exception = py::reinterpret_borrow<py::object>(PyExc_Exception);
  g_exceptions.error = NewException(
      m, "Error",
      "A framegraph call failed. .code is the contract's code (LOOKUP, CONNECTIVITY, EXTRAPOLATION, "
      "INVALID_ARGUMENT, TIMEOUT, PARSE), .message its text, .detail 'past', 'future' or 'no_data' "
      "for an extrapolation (else None).",
      py::make_tuple(exception));
  const py::object base = py::reinterpret_borrow<py::object>(g_exceptions.error);
  auto builtin = [](PyObject* cls) { return py::reinterpret_borrow<py::object>(cls); };
  g_exceptions.lookup = NewException(m, "LookupError", "LOOKUP: an unknown frame, or a loop (tf2 LookupException).",
                                     py::make_tuple(base, builtin(PyExc_LookupError)));
  g_exceptions.connectivity = NewException(
      m, "ConnectivityError", "CONNECTIVITY: the frames are in different trees (tf2 ConnectivityException).",
      py::make_tuple(base));
  g_exceptions.extrapolation = NewException(
      m, "ExtrapolationError",
      "EXTRAPOLATION: the time is outside the data; .detail is 'past', 'future' or 'no_data'.",
      py::make_tuple(base));
  g_exceptions.invalid_argument =
      NewException(m, "InvalidArgumentError", "INVALID_ARGUMENT: a value outside its domain; the message names it.",
                   py::make_tuple(base, builtin(PyExc_ValueError)));
  g_exceptions.timeout = NewException(m, "TimeoutError", "TIMEOUT: no answer in time (tf2 TimeoutException).",
                                      py::make_tuple(base, builtin(PyExc_TimeoutError)));
  g_exceptions.parse = NewException(m, "ParseError", "PARSE: a request that does not follow the contract's grammar.",
                                    py::make_tuple(base, builtin(PyExc_ValueError)));
}

void Raise(const core::Error& error) {
  PyObject* cls = ClassOf(error.code);
  py::object instance = py::reinterpret_borrow<py::object>(cls)(error.message);
  instance.attr("code") = std::string(core::ToString(error.code));
  instance.attr("message") = error.message;
  instance.attr("detail") = error.extrapolation == core::ExtrapolationKind::kNone
                                ? py::object(py::none())
                                : py::object(py::str(std::string(core::ToString(error.extrapolation))));
  PyErr_SetObject(cls, instance.ptr());
  throw py::error_already_set();
}

void RaiseInvalidArgument(std::string message) { Raise(core::InvalidArgument(std::move(message))); }

core::TimePoint TimeArgument(const py::object& seconds, std::string_view field) {
  if (seconds.is_none()) return core::kTimeZero;
  // Any real number (float, int, numpy scalars), but not a bool or a string.
  const bool number = !PyBool_Check(seconds.ptr()) && !PyUnicode_Check(seconds.ptr()) &&
                      PyNumber_Check(seconds.ptr()) != 0;
  const double value = number ? PyFloat_AsDouble(seconds.ptr()) : -1.0;
  if (!number || (value == -1.0 && PyErr_Occurred() != nullptr)) {
    PyErr_Clear();
    RaiseInvalidArgument(core::StrCat("field \"", field, "\" must be seconds since 1970 (a number) or None, got ",
                                      std::string(py::str(py::type::of(seconds).attr("__name__")))));
  }
  return Take(core::TimeFromSeconds(value, field));
}

double TimeToPython(core::TimePoint t) { return core::ToSeconds(t); }

core::Duration TimeoutArgument(const py::object& seconds, core::Duration fallback) {
  if (seconds.is_none()) return fallback;
  const double s = seconds.cast<double>();
  if (!std::isfinite(s) || s < 0 || s > 1e6) {
    RaiseInvalidArgument(core::StrCat("field \"timeout\" must be seconds in [0, 1e6], got ", std::to_string(s)));
  }
  return core::Duration(static_cast<std::int64_t>(std::llround(s * 1e9)));
}

void BindTransform(py::module_& m) {
  py::class_<StampedPose>(m, "Transform",
                          "X_target_source at .stamp: the pose of source in target, which maps points measured in "
                          "source into target (tf2's lookupTransform(target, source)).")
      .def_property_readonly(
          "translation", [](const StampedPose& p) { return Eigen::Vector3d(p.X.translation()); },
          "p_TS: numpy (3,), meters")
      .def_property_readonly(
          "quaternion",
          [](const StampedPose& p) {
            const Eigen::Quaterniond& q = p.X.rotation().quaternion();
            return Eigen::Vector4d(q.w(), q.x(), q.y(), q.z());
          },
          "R_TS as a unit quaternion: numpy (4,), (w, x, y, z), w >= 0")
      .def_property_readonly(
          "rotation_matrix", [](const StampedPose& p) { return p.X.rotation().ToMatrix(); }, "R_TS: numpy (3, 3)")
      .def_property_readonly(
          "matrix", [](const StampedPose& p) { return p.X.ToMatrix4(); }, "X_TS homogeneous: numpy (4, 4)")
      .def_property_readonly(
          "stamp", [](const StampedPose& p) { return TimeToPython(p.stamp); }, "seconds since 1970 (float)")
      .def_readonly("target", &StampedPose::target)
      .def_readonly("source", &StampedPose::source)
      .def(
          "transform_points",
          [](const StampedPose& p, const Eigen::Ref<const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>>&
                                       points) {
            Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> out(points.rows(), 3);
            for (Eigen::Index i = 0; i < points.rows(); ++i) out.row(i) = (p.X * Eigen::Vector3d(points.row(i)));
            return out;
          },
          py::arg("points"), "p_T = X_TS · p_S for each row of an (N, 3) array")
      .def("__repr__", [](const StampedPose& p) {
        const Eigen::Vector3d t = p.X.translation();
        const Eigen::Quaterniond& q = p.X.rotation().quaternion();
        return core::StrCat("Transform(target=", std::string(py::repr(py::str(p.target))),
                            ", source=", std::string(py::repr(py::str(p.source))),
                            ", stamp=", std::to_string(TimeToPython(p.stamp)), ", translation=[",
                            std::to_string(t.x()), ", ", std::to_string(t.y()), ", ", std::to_string(t.z()),
                            "], quaternion=[", std::to_string(q.w()), ", ", std::to_string(q.x()), ", ",
                            std::to_string(q.y()), ", ", std::to_string(q.z()), "])");
      });
}

}  // namespace framegraph::python

PYBIND11_MODULE(_framegraph, m) {
  m.doc() = "framegraph's extension module; import the package `framegraph` instead (docs/python.md).";
  framegraph::python::RecordMainThread();
  framegraph::python::DefineExceptions(m);
  framegraph::python::BindTransform(m);
  framegraph::python::BindLocal(m);
  framegraph::python::BindArrays(m);
  framegraph::python::BindClient(m);
}
