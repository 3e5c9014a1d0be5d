// framegraph.Client: the C++ client (framegraph::client::Client) for Python.
//
// The GIL: every call that waits on DDS releases it first (arguments are converted before, results
// after), so other Python threads run while a lookup is in flight, and calls from many threads
// proceed in parallel through the C++ client, which is thread-safe.
//
// Callbacks (pose subscriptions, awaitables) arrive on Cyclone's threads; each takes the GIL to
// run Python. Interpreter shutdown: an atexit hook marks the module as finishing and closes every
// live subscription first (with the GIL released, so a callback waiting for the GIL can finish);
// a callback that arrives after that returns without touching Python.

#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include <pybind11/eigen.h>
#include <pybind11/functional.h>
#include <pybind11/stl.h>

#include "common.h"
#include "framegraph/client/broadcaster.h"
#include "framegraph/client/client.h"
#include "framegraph/client/json_codec.h"
#include "framegraph/client/pose_subscription.h"
#include "framegraph/core/str_cat.h"

namespace framegraph::python {
namespace {

// Set by the atexit hook: from then on no callback enters Python.
std::atomic<bool> g_finishing{false};

core::RigidTransform PoseArgument(const Eigen::Vector3d& translation, const Eigen::Vector4d& q_wxyz) {
  core::Result<core::Rotation> R = core::Rotation::FromQuaternion(q_wxyz[0], q_wxyz[1], q_wxyz[2], q_wxyz[3]);
  if (!R) {
    core::Error error = std::move(R).error();
    error.message = "field \"rotation\": " + error.message;
    Raise(error);
  }
  core::Result<core::RigidTransform> X = core::RigidTransform::Make(*R, translation);
  if (!X) {
    core::Error error = std::move(X).error();
    error.message = "field \"translation\": " + error.message;
    Raise(error);
  }
  return *X;
}

// A live pose subscription. Its Python callback is only touched with the GIL held; Close() is
// idempotent and called by close(), by the destructor of the Python object, or at exit.
class Subscription : public std::enable_shared_from_this<Subscription> {
 public:
  explicit Subscription(const py::function& callback) : callback_(callback.inc_ref().ptr()) {}
  ~Subscription() = default;  // callback_ was released by Close(), under the GIL

  void Open(client::Client& client, const std::string& name);
  // Precondition: the GIL is held.
  void Close();
  bool closed() const { return closed_.load(); }
  std::uint64_t received() const { return received_.load(); }

 private:
  void Deliver(const client::PoseUpdate& update);

  std::atomic<bool> closed_{false};
  std::atomic<std::uint64_t> received_{0};
  std::unique_ptr<client::PoseSubscription> subscription_;
  // A raw reference, released under the GIL in Close(): the last owner of a Subscription may be a
  // Cyclone thread without the GIL, where no Python object may be touched.
  PyObject* callback_;
};

std::mutex g_live_mutex;
std::set<std::shared_ptr<Subscription>> g_live;  // every open subscription, for the atexit hook

void Subscription::Open(client::Client& client, const std::string& name) {
  // The C++ callback holds a weak reference: the subscription may be gone when a late sample comes.
  std::weak_ptr<Subscription> weak = weak_from_this();
  std::unique_ptr<client::PoseSubscription> subscription;
  try {
    ReleaseGil release;  // the last sample may be delivered right away, on a Cyclone thread
    subscription = client.SubscribePose(name, [weak](const client::PoseUpdate& update) {
      if (std::shared_ptr<Subscription> self = weak.lock()) self->Deliver(update);
    });
  } catch (...) {
    closed_.store(true);
    Py_CLEAR(callback_);
    throw;
  }
  subscription_ = std::move(subscription);
  std::lock_guard lock(g_live_mutex);
  g_live.insert(shared_from_this());
}

void Subscription::Deliver(const client::PoseUpdate& update) {
  if (closed_.load() || g_finishing.load()) return;
  py::gil_scoped_acquire gil;
  if (closed_.load() || g_finishing.load()) return;  // closed while this thread waited for the GIL
  received_.fetch_add(1);
  StampedPose pose{update.X_target_source, update.stamp, update.target, update.source};
  try {
    py::reinterpret_borrow<py::object>(callback_)(pose, update.seq);
  } catch (py::error_already_set& e) {
    // An exception in a callback cannot propagate into Cyclone's thread: report it as Python
    // reports exceptions in threads it cannot raise into.
    e.discard_as_unraisable("framegraph pose subscription callback");
  }
}

void Subscription::Close() {
  if (closed_.exchange(true)) return;
  {
    std::unique_ptr<client::PoseSubscription> subscription = std::move(subscription_);
    // Destroying the reader waits for a callback in progress, which may be waiting for the GIL.
    ReleaseGil release;
    subscription.reset();
  }
  Py_CLEAR(callback_);
  std::shared_ptr<Subscription> self = shared_from_this();
  std::lock_guard lock(g_live_mutex);
  g_live.erase(self);
}

void CloseAllAtExit() {
  CloseTheGilGate();
  g_finishing.store(true);
  std::set<std::shared_ptr<Subscription>> live;
  {
    std::lock_guard lock(g_live_mutex);
    live = g_live;
  }
  for (const auto& s : live) s->Close();
}

// The Python handle of a Subscription.
class SubscriptionHandle {
 public:
  explicit SubscriptionHandle(std::shared_ptr<Subscription> s) : s_(std::move(s)) {}
  // Never copied: a copy's destructor would close the subscription under the original (returned
  // to Python as a unique_ptr for that reason).
  SubscriptionHandle(const SubscriptionHandle&) = delete;
  SubscriptionHandle& operator=(const SubscriptionHandle&) = delete;
  ~SubscriptionHandle() {
    if (s_ != nullptr && !s_->closed()) s_->Close();
  }
  void close() { s_->Close(); }
  bool closed() const { return s_->closed(); }
  std::uint64_t received() const { return s_->received(); }

 private:
  std::shared_ptr<Subscription> s_;
};

class PyBroadcaster {
 public:
  PyBroadcaster(client::Client& client, const std::string& authority, bool is_static) : is_static_(is_static) {
    ReleaseGil release;
    if (is_static) {
      static_ = std::make_unique<client::StaticBroadcaster>(client, authority);
    } else {
      dynamic_ = std::make_unique<client::Broadcaster>(client, authority);
    }
  }
  ~PyBroadcaster() {
    ReleaseGil release;
    dynamic_.reset();
    static_.reset();
  }
  void Send(const std::string& parent, const std::string& child, const Eigen::Vector3d& translation,
            const Eigen::Vector4d& quaternion, const py::object& stamp) {
    const core::RigidTransform X_PC = PoseArgument(translation, quaternion);
    const core::TimePoint t = TimeArgument(stamp, "stamp");
    try {
      ReleaseGil release;
      if (is_static_) {
        static_->SendTransform(parent, child, X_PC);
      } else {
        dynamic_->SendTransform(parent, child, t, X_PC);
      }
    } catch (const std::invalid_argument& e) {
      RaiseInvalidArgument(e.what());
    }
  }

 private:
  bool is_static_;
  std::unique_ptr<client::Broadcaster> dynamic_;
  std::unique_ptr<client::StaticBroadcaster> static_;
};

// The batch contract's lines as Client::Batch takes them: each line parsed, and the requests of
// those that parse appended to *requests, in order.
std::vector<client::ParsedLine> ParseLines(const std::vector<std::string>& lines, std::vector<core::Request>* requests) {
  std::vector<client::ParsedLine> parsed;
  parsed.reserve(lines.size());
  for (const std::string& line : lines) {
    parsed.push_back(client::ParseLine(line));
    if (parsed.back().request) requests->push_back(*parsed.back().request);
  }
  return parsed;
}

// One reply line per parsed line: a line that did not parse gets its error, the others the next
// reply in order (a missing one, as Client::Batch pads, is PARSE "missing reply").
std::vector<std::string> FormatLines(const std::vector<client::ParsedLine>& parsed,
                                     const std::vector<core::Reply>& replies) {
  std::vector<std::string> out;
  out.reserve(parsed.size());
  std::size_t next = 0;
  for (const client::ParsedLine& p : parsed) {
    if (!p.request) {
      out.push_back(client::FormatReply(core::Reply(p.request.error()), p.id));
      continue;
    }
    const core::Reply missing(core::Error{core::ErrorCode::kParse, "missing reply", core::ExtrapolationKind::kNone});
    out.push_back(client::FormatReply(next < replies.size() ? replies[next] : missing, p.id));
    ++next;
  }
  return out;
}

class PyClient {
 public:
  PyClient(int domain, const std::optional<std::string>& config, double timeout_s, int spin_us) {
    if (domain < 0 || domain > 232) {
      RaiseInvalidArgument(core::StrCat("field \"domain\" must be a DDS domain id in [0, 232], got ",
                                        std::to_string(domain)));
    }
    if (spin_us < 0 || spin_us > 10000) {
      RaiseInvalidArgument(core::StrCat("field \"spin_us\" must be in [0, 10000], got ", std::to_string(spin_us)));
    }
    client::ClientOptions options;
    options.domain_id = domain;
    options.spin = std::chrono::microseconds(spin_us);
    options.cyclone_config = config.value_or("");
    const core::Duration timeout = TimeoutArgument(py::float_(timeout_s), core::Duration{});
    options.default_timeout = std::chrono::duration_cast<std::chrono::milliseconds>(timeout);
    timeout_ = timeout;
    ReleaseGil release;
    client_ = std::make_unique<client::Client>(options);
  }
  ~PyClient() {
    ReleaseGil release;  // joins the client's thread, which may wait for the GIL
    client_.reset();
  }

  client::Client& client() { return *client_; }

  bool WaitForServer(const py::object& timeout) {
    const core::Duration t = TimeoutArgument(timeout, timeout_);
    ReleaseGil release;
    return client_->WaitForServer(t);
  }

  StampedPose Lookup(const std::string& target, const std::string& source, const py::object& time,
                     const py::object& source_time, const std::optional<std::string>& fixed,
                     const py::object& timeout) {
    const core::TimePoint t = TimeArgument(time, "time");
    const core::Duration d = TimeoutArgument(timeout, timeout_);
    if (fixed.has_value() != !source_time.is_none()) {
      RaiseInvalidArgument("time travel needs both \"source_time\" and \"fixed\"");
    }
    client::Client::StampedResult result = [&] {
      if (fixed) {
        const core::TimePoint ts = TimeArgument(source_time, "source_time");
        ReleaseGil release;
        return client_->Lookup(target, t, source, ts, *fixed, d);
      }
      ReleaseGil release;
      return client_->Lookup(target, source, t, d);
    }();
    const core::StampedTransform st = Take(std::move(result));
    return StampedPose{st.X_target_source, st.stamp, target, source};
  }

  // For python/bench/python_bench.py: `n` latest-time lookups made from C++ through this same
  // client, without the GIL, each timed like the Python loop times its calls. Interleaving its
  // chunks with the Python loop's compares the binding against the C++ client under the same
  // conditions (same process, participant and moment). Returns the microseconds of each call.
  std::vector<double> TimeCppLookups(const std::string& target, const std::string& source, int n) {
    if (n < 1 || n > 10'000'000) RaiseInvalidArgument("field \"n\" must be in [1, 10000000]");
    std::vector<double> us;
    us.reserve(static_cast<std::size_t>(n));
    ReleaseGil release;
    for (int i = 0; i < n; ++i) {
      const auto t0 = std::chrono::steady_clock::now();
      client::Client::StampedResult result = client_->Lookup(target, source, core::TimePoint{}, timeout_);
      const auto t1 = std::chrono::steady_clock::now();
      if (!result.ok()) {
        py::gil_scoped_acquire gil;
        Take(std::move(result));  // raises the contract's exception
      }
      us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    }
    return us;
  }

  bool CanTransform(const std::string& target, const std::string& source, const py::object& time,
                    const py::object& timeout) {
    const core::TimePoint t = TimeArgument(time, "time");
    const core::Duration d = TimeoutArgument(timeout, timeout_);
    core::Result<core::CanTransformReply> reply = [&] {
      ReleaseGil release;
      return client_->CanTransform(target, source, t, d);
    }();
    return Take(std::move(reply)).possible();
  }

  StampedPose WaitForTransform(const std::string& target, const std::string& source, const py::object& time,
                               const py::object& timeout) {
    const core::TimePoint t = TimeArgument(time, "time");
    const core::Duration d = TimeoutArgument(timeout, timeout_);
    client::Client::StampedResult result = [&] {
      ReleaseGil release;
      return client_->WaitForTransform(target, source, t, d);
    }();
    const core::StampedTransform st = Take(std::move(result));
    return StampedPose{st.X_target_source, st.stamp, target, source};
  }

  void Set(const std::string& parent, const std::string& child, const Eigen::Vector3d& translation,
           const Eigen::Vector4d& quaternion, const py::object& stamp, bool is_static, const py::object& timeout) {
    const core::RigidTransform X_PC = PoseArgument(translation, quaternion);
    const core::TimePoint t = TimeArgument(stamp, "stamp");
    const core::Duration d = TimeoutArgument(timeout, timeout_);
    core::Status status = [&] {
      ReleaseGil release;
      return client_->Set(parent, child, t, X_PC, is_static, d);
    }();
    Take(std::move(status));
  }

  py::list Frames(const py::object& timeout) {
    const core::Duration d = TimeoutArgument(timeout, timeout_);
    core::Result<std::vector<core::FrameInfo>> frames = [&] {
      ReleaseGil release;
      return client_->ListFrames(d);
    }();
    py::list out;
    for (const core::FrameInfo& f : Take(std::move(frames))) {
      py::dict frame;
      frame["name"] = f.name;
      frame["parent"] = f.parent;
      frame["static"] = f.is_static;
      frame["latest_stamp"] = TimeToPython(f.latest_stamp);
      frame["oldest_stamp"] = TimeToPython(f.oldest_stamp);
      frame["samples"] = f.sample_count;
      frame["authority"] = f.authority;
      out.append(frame);
    }
    return out;
  }

  // The batch contract over DDS, line by line as `framegraph batch --domain` answers it: ParseLine,
  // the server's core::Execute, FormatReply.
  std::string ExecuteLine(const std::string& line, const py::object& timeout) {
    const core::Duration d = TimeoutArgument(timeout, timeout_);
    ReleaseGil release;
    client::ParsedLine parsed = client::ParseLine(line);
    const core::Reply reply = parsed.request ? client_->Execute(*parsed.request, d) : core::Reply(parsed.request.error());
    return client::FormatReply(reply, parsed.id);
  }
  // Many lines in one round trip (the requests the lines parse to; a line that does not parse gets
  // its error in its place). The server answers them in order, so a set before a lookup counts.
  std::vector<std::string> ExecuteLines(const std::vector<std::string>& lines, const py::object& timeout) {
    const core::Duration d = TimeoutArgument(timeout, timeout_);
    ReleaseGil release;
    std::vector<core::Request> requests;
    const std::vector<client::ParsedLine> parsed = ParseLines(lines, &requests);
    std::vector<core::Reply> replies;
    if (!requests.empty()) replies = client_->Batch(requests, d);
    return FormatLines(parsed, replies);
  }

  void CreatePoseStream(const std::string& name, const std::string& target, const std::string& source, double rate_hz,
                        const py::object& timeout) {
    const core::Duration d = TimeoutArgument(timeout, timeout_);
    core::Status status = [&] {
      ReleaseGil release;
      return client_->CreatePoseStream(name, target, source, rate_hz, d);
    }();
    Take(std::move(status));
  }
  void DeletePoseStream(const std::string& name, const py::object& timeout) {
    const core::Duration d = TimeoutArgument(timeout, timeout_);
    core::Status status = [&] {
      ReleaseGil release;
      return client_->DeletePoseStream(name, d);
    }();
    Take(std::move(status));
  }

  // The awaitable lookup: `done(result_or_none, error_or_none)` is called once, on a Cyclone thread
  // (or the client's executor), holding the GIL; the Python layer hands it to the event loop.
  void LookupAsync(const std::string& target, const std::string& source, const py::object& time,
                   const py::object& timeout, py::function done) {
    const core::TimePoint t = TimeArgument(time, "time");
    const core::Duration d = TimeoutArgument(timeout, timeout_);
    // A raw reference, released under the GIL once called: the lambda itself is destroyed on a
    // thread that does not hold the GIL. (At exit it is left: no Python is left to release it to.)
    PyObject* callback = done.inc_ref().ptr();
    ReleaseGil release;
    client_->LookupAsync(target, source, t, d, [callback, target, source](client::Client::StampedResult result) {
      if (g_finishing.load()) return;
      py::gil_scoped_acquire gil;
      const py::object call = py::reinterpret_steal<py::object>(callback);
      try {
        if (result.ok()) {
          call(StampedPose{result->X_target_source, result->stamp, target, source}, py::none());
        } else {
          const core::Error& e = result.error();
          call(py::none(), py::make_tuple(std::string(core::ToString(e.code)), e.message,
                                                 std::string(core::ToString(e.extrapolation))));
        }
      } catch (py::error_already_set& e) {
        e.discard_as_unraisable("framegraph lookup_async completion");
      }
    });
  }

  // The batch contract, awaitable: the lines go out in one call, as ExecuteLines sends them, and
  // `done(reply_lines, None)` is called once, on a Cyclone thread (or the client's executor),
  // holding the GIL. The replies are formatted before the GIL is taken.
  void ExecuteLinesAsync(const std::vector<std::string>& lines, const py::object& timeout, py::function done) {
    const core::Duration d = TimeoutArgument(timeout, timeout_);
    std::vector<core::Request> requests;
    auto parsed = std::make_shared<const std::vector<client::ParsedLine>>(ParseLines(lines, &requests));
    std::vector<core::ServiceOp> ops(requests.begin(), requests.end());
    PyObject* callback = done.inc_ref().ptr();  // released under the GIL, as in LookupAsync
    auto finish = [callback, parsed](std::vector<core::ServiceResult> results) {
      if (g_finishing.load()) return;
      // One result per op; a missing one reads as Client::Batch writes it.
      std::vector<core::Reply> replies;
      replies.reserve(results.size());
      for (const core::ServiceResult& r : results) replies.push_back(core::AsReply(r));
      const std::vector<std::string> out = FormatLines(*parsed, replies);
      py::gil_scoped_acquire gil;
      const py::object call = py::reinterpret_steal<py::object>(callback);
      try {
        call(out, py::none());
      } catch (py::error_already_set& e) {
        e.discard_as_unraisable("framegraph batch_async completion");
      }
    };
    if (ops.empty()) {
      finish({});  // nothing to send: every line was refused by the parser
      return;
    }
    ReleaseGil release;
    client_->CallAsync(std::move(ops), d, std::move(finish));
  }

  std::string Id() const { return client_->id().ToString(); }

 private:
  std::unique_ptr<client::Client> client_;
  core::Duration timeout_{};
};

}  // namespace

void BindClient(py::module_& m) {
  py::class_<SubscriptionHandle>(m, "PoseSubscription", "A live subscription to a pose stream; close() ends it.")
      .def("close", &SubscriptionHandle::close)
      .def_property_readonly("closed", &SubscriptionHandle::closed)
      .def_property_readonly("received", &SubscriptionHandle::received)
      .def("__enter__", [](py::object self) { return self; })
      .def("__exit__", [](SubscriptionHandle& s, py::args) { s.close(); });

  py::class_<PyBroadcaster>(m, "Broadcaster", "Publishes transforms on framegraph/tf (or tf_static), as tf2_ros does.")
      .def("send", &PyBroadcaster::Send, py::arg("parent"), py::arg("child"), py::arg("translation"),
           py::arg("quaternion"), py::arg("stamp") = py::none());

  py::class_<PyClient>(m, "_Client")
      .def(py::init<int, const std::optional<std::string>&, double, int>(), py::arg("domain") = 0,
           py::arg("config") = py::none(), py::arg("timeout") = 2.0, py::kw_only(), py::arg("spin_us") = 100)
      .def("wait_for_server", &PyClient::WaitForServer, py::arg("timeout") = py::none())
      .def("lookup", &PyClient::Lookup, py::arg("target"), py::arg("source"), py::arg("time") = py::none(),
           py::kw_only(), py::arg("source_time") = py::none(), py::arg("fixed") = py::none(),
           py::arg("timeout") = py::none())
      .def("can_transform", &PyClient::CanTransform, py::arg("target"), py::arg("source"),
           py::arg("time") = py::none(), py::kw_only(), py::arg("timeout") = py::none())
      .def("wait_for_transform", &PyClient::WaitForTransform, py::arg("target"), py::arg("source"),
           py::arg("time") = py::none(), py::kw_only(), py::arg("timeout") = py::none())
      .def("set", &PyClient::Set, py::arg("parent"), py::arg("child"), py::arg("translation"), py::arg("quaternion"),
           py::arg("stamp") = py::none(), py::arg("static") = false, py::kw_only(), py::arg("timeout") = py::none())
      .def("frames", &PyClient::Frames, py::kw_only(), py::arg("timeout") = py::none())
      .def("execute_line", &PyClient::ExecuteLine, py::arg("line"), py::arg("timeout") = py::none())
      .def("execute_lines", &PyClient::ExecuteLines, py::arg("lines"), py::arg("timeout") = py::none())
      .def("create_pose_stream", &PyClient::CreatePoseStream, py::arg("name"), py::arg("target"), py::arg("source"),
           py::arg("rate_hz") = 0.0, py::kw_only(), py::arg("timeout") = py::none())
      .def("delete_pose_stream", &PyClient::DeletePoseStream, py::arg("name"), py::kw_only(),
           py::arg("timeout") = py::none())
      .def(
          "subscribe_pose",
          [](PyClient& self, const std::string& name, py::function callback) {
            auto subscription = std::make_shared<Subscription>(callback);
            subscription->Open(self.client(), name);
            return std::make_unique<SubscriptionHandle>(std::move(subscription));
          },
          py::arg("name"), py::arg("callback"), py::keep_alive<0, 1>())
      .def(
          "broadcaster",
          [](PyClient& self, const std::string& authority, bool is_static) {
            return std::make_unique<PyBroadcaster>(self.client(), authority, is_static);
          },
          py::arg("authority") = "broadcaster", py::arg("static") = false, py::keep_alive<0, 1>())
      .def("_time_cpp_lookups", &PyClient::TimeCppLookups, py::arg("target"), py::arg("source"), py::arg("n"))
      .def("_lookup_async", &PyClient::LookupAsync, py::arg("target"), py::arg("source"), py::arg("time"),
           py::arg("timeout"), py::arg("done"))
      .def("_execute_lines_async", &PyClient::ExecuteLinesAsync, py::arg("lines"), py::arg("timeout"),
           py::arg("done"))
      .def_property_readonly("id", &PyClient::Id);

  py::module_::import("atexit").attr("register")(py::cpp_function(&CloseAllAtExit));
}

}  // namespace framegraph::python
