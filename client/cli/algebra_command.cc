#include "algebra_command.h"

#include <charconv>
#include <cmath>
#include <iostream>
#include <system_error>
#include <utility>

#include "convert_command.h"
#include "framegraph/client/json_codec.h"
#include "framegraph/core/frame_graph.h"
#include "framegraph/core/str_cat.h"

namespace framegraph::cli {
namespace {

core::Result<double> Number(const std::string& text, std::string_view what) {
  double value = 0;
  const char* first = text.data();
  const char* last = text.data() + text.size();
  if (!text.empty() && *first == '+') ++first;
  const auto [ptr, ec] = std::from_chars(first, last, value);
  if (ec != std::errc() || ptr != last || text.empty() || !std::isfinite(value)) {
    return core::InvalidArgument(core::StrCat(what, " must be a finite number, got \"", text, "\""));
  }
  return value;
}

core::Result<core::RotationRep> Rep(const std::vector<std::string>& values, bool in_degrees, std::string_view flag) {
  return ParseConvertInput(values, in_degrees, flag);
}

// X Y Z then a REP.
core::Result<core::PoseRep> Pose(const std::vector<std::string>& values, bool in_degrees, std::string_view flag) {
  if (values.size() < 4) {
    return core::InvalidArgument(core::StrCat(flag, " takes X Y Z then a rotation (KIND VALUES...), got ",
                                              std::to_string(values.size()), " values"));
  }
  core::PoseRep pose;
  for (std::size_t i = 0; i < 3; ++i) {
    core::Result<double> v = Number(values[i], core::StrCat(flag, " translation value ", std::to_string(i + 1)));
    if (!v) return std::move(v).error();
    pose.translation(static_cast<Eigen::Index>(i)) = *v;
  }
  core::Result<core::RotationRep> rep =
      Rep(std::vector<std::string>(values.begin() + 3, values.end()), in_degrees, flag);
  if (!rep) return std::move(rep).error();
  pose.rotation = std::move(*rep);
  return pose;
}

core::Result<core::RepOutput> Output(const AlgebraOptions& o) {
  const std::optional<core::RotationKind> kind = core::ParseRotationKind(o.to);
  if (!kind) return core::InvalidArgument(core::StrCat("unknown --to \"", o.to, "\""));
  return core::RepOutput{*kind, *kind == core::RotationKind::kEuler && o.sequence.empty() ? "ZYX" : o.sequence,
                         o.out_degrees};
}

template <typename T>
core::Result<std::vector<T>> Each(const std::vector<std::vector<std::string>>& items, std::string_view flag,
                                  core::Result<T> (*parse)(const std::vector<std::string>&, bool, std::string_view),
                                  bool in_degrees) {
  std::vector<T> out;
  for (std::size_t i = 0; i < items.size(); ++i) {
    core::Result<T> item = parse(items[i], in_degrees, core::StrCat(flag, " #", std::to_string(i + 1)));
    if (!item) return std::move(item).error();
    out.push_back(std::move(*item));
  }
  return out;
}

core::Error Needs(std::string_view what) { return core::InvalidArgument(core::StrCat("this op needs ", what)); }

}  // namespace

core::Result<core::Request> BuildAlgebraRequest(const AlgebraOptions& o) {
  core::Result<core::RepOutput> output = Output(o);
  if (!output) return std::move(output).error();
  const bool deg = o.in_degrees;
  if (o.poses) {
    if (o.op == "compose" || o.op == "inverse") {
      core::Result<std::vector<core::PoseRep>> poses = Each<core::PoseRep>(o.items, "--pose", &Pose, deg);
      if (!poses) return std::move(poses).error();
      if (o.op == "compose") return core::Request(core::ComposePosesRequest{std::move(*poses), *output});
      if (poses->size() != 1) return Needs("exactly one --pose");
      return core::Request(core::InversePoseRequest{std::move(poses->front()), *output});
    }
    if (o.a.empty() || o.b.empty()) return Needs("-a POSE and -b POSE");
    core::Result<core::PoseRep> a = Pose(o.a, deg, "-a");
    if (!a) return std::move(a).error();
    core::Result<core::PoseRep> b = Pose(o.b, deg, "-b");
    if (!b) return std::move(b).error();
    return core::Request(core::InterpolateRequest{std::move(*a), std::move(*b), o.t, *output});
  }
  if (o.op == "slerp" || o.op == "angle") {
    if (o.a.empty() || o.b.empty()) return Needs("-a REP and -b REP");
    core::Result<core::RotationRep> a = Rep(o.a, deg, "-a");
    if (!a) return std::move(a).error();
    core::Result<core::RotationRep> b = Rep(o.b, deg, "-b");
    if (!b) return std::move(b).error();
    if (o.op == "angle") return core::Request(core::AngleRequest{std::move(*a), std::move(*b)});
    return core::Request(core::SlerpRequest{std::move(*a), std::move(*b), o.t, *output});
  }
  core::Result<std::vector<core::RotationRep>> reps = Each<core::RotationRep>(o.items, "--rotation", &Rep, deg);
  if (!reps) return std::move(reps).error();
  if (o.op == "compose") return core::Request(core::ComposeRequest{std::move(*reps), *output});
  if (o.op == "mean") {
    core::MeanRequest m{std::move(*reps), std::nullopt, *output};
    if (!o.weights.empty()) m.weights = o.weights;
    return core::Request(std::move(m));
  }
  if (reps->size() != 1) return Needs("exactly one --rotation");
  if (o.op == "inverse") return core::Request(core::InverseRequest{std::move(reps->front()), *output});
  core::ApplyRequest apply{std::move(reps->front()), {}};
  for (std::size_t i = 0; i < o.vectors.size(); ++i) {
    const std::vector<std::string>& v = o.vectors[i];
    if (v.size() != 3) {
      return core::InvalidArgument(core::StrCat("--vector #", std::to_string(i + 1), " takes X Y Z, got ",
                                                std::to_string(v.size()), " values"));
    }
    Eigen::Vector3d vec;
    for (std::size_t j = 0; j < 3; ++j) {
      core::Result<double> x = Number(v[j], core::StrCat("--vector #", std::to_string(i + 1)));
      if (!x) return std::move(x).error();
      vec(static_cast<Eigen::Index>(j)) = *x;
    }
    apply.vectors.push_back(vec);
  }
  return core::Request(std::move(apply));
}

CLI::App* AlgebraCommand::Register(CLI::App& parent) {
  const bool poses = family_ == "pose";
  options_.poses = poses;
  CLI::App* app = parent.add_subcommand(
      family_, poses ? "Pose algebra (SE(3)): compose, inverse, interpolate" :
                       "Rotation algebra: compose, inverse, apply, slerp, angle, mean");
  app->require_subcommand(1);
  const std::string rep_help = "KIND VALUE...: as convert --from (quaternion W X Y Z | matrix R00..R22 | euler SEQ A1 A2 "
                               "A3 | rpy R P Y | axis_angle X Y Z ANGLE | rotation_vector X Y Z)";
  const std::string pose_help = "X Y Z KIND VALUE...: translation (m), then a rotation as convert --from takes it";
  const auto add_output = [this](CLI::App* sub) {
    sub->add_option("--to", options_.to, "Representation of the result rotation(s)")
        ->capture_default_str()
        ->check(CLI::IsMember({"quaternion", "matrix", "euler", "rpy", "axis_angle", "rotation_vector"}));
    sub->add_option("--sequence", options_.sequence, "Euler sequence of an euler result (default ZYX)");
  };
  const auto add_common = [this](CLI::App* sub) {
    sub->add_flag("--degrees,-d", degrees_, "Angles in degrees, input and output");
    sub->add_flag("--in-degrees", options_.in_degrees, "Input angles (euler, rpy, axis_angle) in degrees");
    sub->add_flag("--out-degrees", options_.out_degrees, "Output angles in degrees");
    sub->add_flag("--local", local_, "Answer here (core::Execute) instead of asking framegraphd");
    flags_.Add(sub, "Seconds to wait for framegraphd (without --local)");
  };
  const auto add = [&](std::string name, std::string help) {
    CLI::App* sub = app->add_subcommand(name, help);
    ops_.emplace_back(std::move(name), sub);
    add_common(sub);
    return sub;
  };
  const auto ab = [&](CLI::App* sub, const std::string& help) {
    sub->add_option("-a", options_.a, help)->required()->expected(1, 13)->allow_extra_args(false);
    sub->add_option("-b", options_.b, help)->required()->expected(1, 13)->allow_extra_args(false);
  };
  const auto fractions = [&](CLI::App* sub) {
    sub->add_option("-t", options_.t, "Fractions in [0, 1] (0 gives a, 1 gives b)")->required()->expected(1, -1);
  };
  if (poses) {
    CLI::App* compose = add("compose", "X = X1·X2·…·Xn");
    compose->add_option("-p,--pose", options_.items, pose_help)->required()->expected(4, 16)->allow_extra_args(false);
    add_output(compose);
    CLI::App* inverse = add("inverse", "X⁻¹");
    inverse->add_option("-p,--pose", options_.items, pose_help)->required()->expected(4, 16)->allow_extra_args(false);
    add_output(inverse);
    CLI::App* interpolate = add("interpolate", "tf2's interpolation: translation lerp, rotation slerp, at each t");
    ab(interpolate, pose_help);
    fractions(interpolate);
    add_output(interpolate);
  } else {
    CLI::App* compose = add("compose", "R = R1·R2·…·Rn");
    compose->add_option("-r,--rotation", options_.items, rep_help)->required()->expected(1, 13)->allow_extra_args(false);
    add_output(compose);
    CLI::App* inverse = add("inverse", "R⁻¹");
    inverse->add_option("-r,--rotation", options_.items, rep_help)->required()->expected(1, 13)->allow_extra_args(false);
    add_output(inverse);
    CLI::App* apply = add("apply", "R·v for each vector");
    apply->add_option("-r,--rotation", options_.items, rep_help)->required()->expected(1, 13)->allow_extra_args(false);
    apply->add_option("-v,--vector", options_.vectors, "X Y Z")->required()->expected(3)->allow_extra_args(false);
    CLI::App* slerp = add("slerp", "Spherical interpolation from a to b (short arc) at each t");
    ab(slerp, rep_help);
    fractions(slerp);
    add_output(slerp);
    CLI::App* angle = add("angle", "Geodesic angle of a⁻¹·b in [0, π] rad");
    ab(angle, rep_help);
    CLI::App* mean = add("mean", "Weighted chordal L2 mean (scipy's Rotation.mean)");
    mean->add_option("-r,--rotation", options_.items, rep_help)->required()->expected(1, 13)->allow_extra_args(false);
    mean->add_option("-w,--weights", options_.weights, "One weight per rotation (default: all 1)")->expected(1, -1);
    add_output(mean);
  }
  app->footer(
      "Prints the reply line of the batch contract (docs/batch.md, \"Algebra\"); --local answers here, otherwise "
      "framegraphd does (same line).\n"
      "Examples:\n"
      "  framegraph rot compose --local -r rpy 0.1 0 0 -r quaternion 0.7071067811865476 0 0 0.7071067811865476\n"
      "  framegraph rot slerp --local -a rpy 0 0 0 -b rpy 0 0 90 -d -t 0 0.5 1 --to rpy\n"
      "  framegraph pose inverse -p 1 2 3 rpy 0 0 90 -d --domain 7\n"
      "Exit status: 0 success, 1 invalid value or no service, 2 usage error.");
  return app;
}

int AlgebraCommand::Run() {
  AlgebraOptions options = options_;
  for (const auto& [name, sub] : ops_) {
    if (sub->parsed()) options.op = name;
  }
  if (degrees_) options.in_degrees = options.out_degrees = true;
  const std::string command = core::StrCat(family_, " ", options.op);
  core::Result<core::Request> request = BuildAlgebraRequest(options);
  if (!request) {
    std::cerr << "framegraph " << command << ": " << request.error().message << "\n";
    return 1;
  }
  core::Reply reply;
  if (local_) {
    core::FrameGraph graph;
    reply = core::Execute(graph, *request);
  } else {
    std::unique_ptr<client::Client> client = ConnectToServer(flags_, command);
    if (client == nullptr) return 1;
    reply = client->Execute(*request, flags_.timeout());
  }
  std::cout << client::FormatReply(reply, std::nullopt) << "\n" << std::flush;
  if (const auto* error = std::get_if<core::Error>(&reply)) {
    std::cerr << "framegraph " << command << ": " << error->message << "\n";
    return 1;
  }
  return 0;
}

}  // namespace framegraph::cli
