// Local execution, with no DDS: a frame graph in the process, answering the batch JSON contract
// (docs/batch.md) through exactly the code `framegraph batch --local` runs, ParseLine →
// core::Execute → FormatReply. The Python layer (framegraph/__init__.py) turns dicts into JSON
// lines and reply lines back into dicts, so every reply is the one `batch --local` prints.

#include <memory>
#include <string>
#include <vector>

#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "common.h"
#include "framegraph/client/json_codec.h"
#include "framegraph/core/frame_graph.h"
#include "framegraph/core/requests.h"

namespace framegraph::python {
namespace {

std::string AnswerLine(core::FrameGraph& graph, const std::string& line) {
  client::ParsedLine parsed = client::ParseLine(line);
  const core::Reply reply = parsed.request ? core::Execute(graph, *parsed.request) : core::Reply(parsed.request.error());
  return client::FormatReply(reply, parsed.id);
}

// Raises the reply's error, if it is one.
const core::Reply& Checked(const core::Reply& reply) {
  if (const auto* error = std::get_if<core::Error>(&reply)) Raise(*error);
  return reply;
}

class LocalGraph {
 public:
  explicit LocalGraph(double cache_time_s) : graph_(Options(cache_time_s)) {}

  std::string ExecuteLine(const std::string& line) {
    ReleaseGil release;
    return AnswerLine(graph_, line);
  }
  std::vector<std::string> ExecuteLines(const std::vector<std::string>& lines) {
    ReleaseGil release;
    std::vector<std::string> out;
    out.reserve(lines.size());
    for (const std::string& line : lines) out.push_back(AnswerLine(graph_, line));
    return out;
  }

  void Set(const std::string& parent, const std::string& child, const Eigen::Vector3d& translation,
           const Eigen::Vector4d& quaternion_wxyz, const py::object& stamp, bool is_static) {
    core::SetRequest request;
    request.parent = parent;
    request.child = child;
    request.stamp = TimeArgument(stamp, "stamp");
    request.is_static = is_static;
    request.p_PoCo_P = translation;
    request.q_PC = {quaternion_wxyz[0], quaternion_wxyz[1], quaternion_wxyz[2], quaternion_wxyz[3]};
    Checked(Run(request));
  }

  StampedPose Lookup(const std::string& target, const std::string& source, const py::object& time) {
    const core::Reply reply = Run(core::LookupRequest{Query(target, source, time)});
    const auto& transform = std::get<core::LookupReply>(Checked(reply)).transform;
    return StampedPose{transform.X_target_source, transform.stamp, target, source};
  }

  bool CanTransform(const std::string& target, const std::string& source, const py::object& time) {
    const core::Reply reply = Run(core::CanTransformRequest{Query(target, source, time)});
    return std::get<core::CanTransformReply>(Checked(reply)).possible();
  }

 private:
  static core::TransformQuery Query(const std::string& target, const std::string& source, const py::object& time) {
    core::TransformQuery query;
    query.target = target;
    query.source = source;
    query.time = TimeArgument(time, "time");
    return query;
  }
  static core::FrameGraphOptions Options(double cache_time_s) {
    if (!(cache_time_s >= 1e-9 && cache_time_s <= 9.2e9)) {
      RaiseInvalidArgument("field \"cache_time\" must be seconds in [1e-9, 9.2e9], got " + std::to_string(cache_time_s));
    }
    core::FrameGraphOptions options;
    options.cache_time = core::Duration(static_cast<std::int64_t>(std::llround(cache_time_s * 1e9)));
    return options;
  }
  core::Reply Run(const core::Request& request) {
    ReleaseGil release;
    return core::Execute(graph_, request);
  }

  core::FrameGraph graph_;
};

}  // namespace

void BindLocal(py::module_& m) {
  py::class_<LocalGraph>(m, "_LocalGraph")
      .def(py::init<double>(), py::arg("cache_time") = 10.0)
      .def("execute_line", &LocalGraph::ExecuteLine, py::arg("line"))
      .def("execute_lines", &LocalGraph::ExecuteLines, py::arg("lines"))
      .def("set", &LocalGraph::Set, py::arg("parent"), py::arg("child"), py::arg("translation"),
           py::arg("quaternion"), py::arg("stamp") = py::none(), py::arg("static") = false)
      .def("lookup", &LocalGraph::Lookup, py::arg("target"), py::arg("source"), py::arg("time") = py::none())
      .def("can_transform", &LocalGraph::CanTransform, py::arg("target"), py::arg("source"),
           py::arg("time") = py::none());
}

}  // namespace framegraph::python
