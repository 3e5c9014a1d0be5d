#include "convert_command.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <iostream>
#include <sstream>
#include <string_view>
#include <system_error>

#include "framegraph/core/str_cat.h"

namespace framegraph::cli {
namespace {

constexpr std::string_view kUsageKinds =
    "quaternion W X Y Z | matrix R00 R01 R02 R10 R11 R12 R20 R21 R22 | euler SEQ A1 A2 A3 | "
    "rpy ROLL PITCH YAW | axis_angle X Y Z ANGLE | rotation_vector X Y Z";

// How numbers are printed: 12 significant digits by default, for reading (rounding noise such as
// 0.30000000000000004 or 2.2e-16 shows as 0.3 and 0); --exact prints the shortest text that reads
// back as the same double, for pasting elsewhere.
struct NumberFormat {
  bool exact = false;

  std::string operator()(double v) const {
    if (!exact && std::abs(v) < 1e-13) v = 0;
    if (v == 0) v = 0;  // no "-0"
    char buffer[64];
    const auto [end, ec] = exact ? std::to_chars(buffer, buffer + sizeof buffer, v)
                                 : std::to_chars(buffer, buffer + sizeof buffer, v, std::chars_format::general, 12);
    if (ec != std::errc()) return "?";
    return std::string(buffer, end);
  }
  std::string List(std::initializer_list<double> values) const {
    std::string out = "[";
    for (double v : values) out += (out.size() > 1 ? ", " : "") + (*this)(v);
    return out + "]";
  }
};

core::Result<double> ParseNumber(const std::string& text, std::string_view what) {
  double value = 0;
  const char* first = text.data();
  const char* last = text.data() + text.size();
  if (!text.empty() && *first == '+') ++first;  // from_chars does not take a leading '+'
  const auto [ptr, ec] = std::from_chars(first, last, value);
  if (ec == std::errc::result_out_of_range) {
    return core::InvalidArgument(std::string(what) + " is out of range: \"" + text + "\"");
  }
  if (ec != std::errc() || ptr != last || text.empty()) {
    return core::InvalidArgument(std::string(what) + " must be a number, got \"" + text + "\"");
  }
  if (!std::isfinite(value)) {
    return core::InvalidArgument(std::string(what) + " must be finite, got \"" + text + "\"");
  }
  return value;
}

core::Error WrongCount(std::string_view flag, std::string_view kind, std::size_t want, std::size_t got,
                       std::string_view names) {
  return core::InvalidArgument(core::StrCat(flag, " ", kind, " takes ", std::to_string(want), " values (", names,
                                            "), got ", std::to_string(got)));
}

// The printed name of an angle unit.
std::string_view Unit(bool degrees) { return degrees ? "deg" : "rad"; }

void Print(const core::RotationRep& rep, bool gimbal_lock, const NumberFormat& num, std::ostream& out) {
  const auto list = [&num](std::initializer_list<double> values) { return num.List(values); };
  const std::string lock = !gimbal_lock                                        ? ""
                           : std::holds_alternative<core::RpyRep>(rep) ? "   (gimbal lock: roll is set to 0)"
                                                                       : "   (gimbal lock: the third angle is set to 0)";
  std::visit(
      [&](const auto& r) {
        using T = std::decay_t<decltype(r)>;
        if constexpr (std::is_same_v<T, core::QuaternionRep>) {
          out << "quaternion (w, x, y, z): " << list({r.q.w, r.q.x, r.q.y, r.q.z}) << "\n";
        } else if constexpr (std::is_same_v<T, core::MatrixRep>) {
          // Columns padded to a common width so the matrix reads as one.
          std::size_t width = 0;
          for (const auto& row : r.rows) {
            for (double v : row) width = std::max(width, num(v).size());
          }
          out << "matrix (rows):\n";
          for (const auto& row : r.rows) {
            out << "  [";
            for (std::size_t j = 0; j < 3; ++j) {
              const std::string text = num(row[j]);
              out << (j ? ", " : "") << std::string(width - text.size(), ' ') << text;
            }
            out << "]\n";
          }
        } else if constexpr (std::is_same_v<T, core::EulerRep>) {
          out << "euler " << r.sequence << " (" << Unit(r.degrees)
              << "): " << list({r.angles[0], r.angles[1], r.angles[2]}) << lock << "\n";
        } else if constexpr (std::is_same_v<T, core::RpyRep>) {
          out << "rpy (" << Unit(r.degrees) << "): roll " << num(r.roll) << ", pitch " << num(r.pitch) << ", yaw "
              << num(r.yaw) << lock << "\n";
        } else if constexpr (std::is_same_v<T, core::AxisAngleRep>) {
          out << "axis_angle: axis " << list({r.axis.x(), r.axis.y(), r.axis.z()}) << ", angle " << num(r.angle) << " "
              << Unit(r.degrees) << "\n";
        } else {
          const Eigen::Vector3d& v = r.rotation_vector;
          out << "rotation_vector (rad): " << list({v.x(), v.y(), v.z()}) << "\n";
        }
      },
      rep);
}

}  // namespace

core::Result<core::RotationRep> ParseConvertInput(const std::vector<std::string>& from, bool in_degrees,
                                                  std::string_view flag) {
  if (from.empty()) {
    return core::InvalidArgument(core::StrCat(flag, " needs a representation and its values: ", kUsageKinds));
  }
  const std::string& kind_name = from[0];
  const std::optional<core::RotationKind> kind = core::ParseRotationKind(kind_name);
  if (!kind) {
    return core::InvalidArgument(
        core::StrCat("unknown representation \"", kind_name, "\" after ", flag, "; expected one of: ", kUsageKinds));
  }
  // The values after the kind (for euler, after the sequence).
  const std::size_t first_value = *kind == core::RotationKind::kEuler ? 2 : 1;
  std::vector<double> v;
  for (std::size_t i = first_value; i < from.size(); ++i) {
    core::Result<double> number = ParseNumber(from[i], core::StrCat("value ", std::to_string(i - first_value + 1), " of ", flag, " ", kind_name));
    if (!number) return std::move(number).error();
    v.push_back(*number);
  }
  switch (*kind) {
    case core::RotationKind::kQuaternion:
      if (v.size() != 4) return WrongCount(flag, kind_name, 4, v.size(), "W X Y Z");
      return core::RotationRep(core::QuaternionRep{core::QuaternionWxyz{v[0], v[1], v[2], v[3]}});
    case core::RotationKind::kMatrix: {
      if (v.size() != 9) return WrongCount(flag, kind_name, 9, v.size(), "the 9 entries row by row");
      core::MatrixRep m;
      for (std::size_t i = 0; i < 9; ++i) m.rows[i / 3][i % 3] = v[i];
      return core::RotationRep(m);
    }
    case core::RotationKind::kEuler: {
      if (from.size() < 2) {
        return core::InvalidArgument(
            core::StrCat(flag, " euler needs a sequence first, e.g. ", flag, " euler ZYX 0.3 0.2 0.1"));
      }
      if (v.size() != 3) return WrongCount(flag, kind_name, 3, v.size(), "after the sequence: A1 A2 A3");
      return core::RotationRep(core::EulerRep{from[1], {v[0], v[1], v[2]}, in_degrees});
    }
    case core::RotationKind::kRpy:
      if (v.size() != 3) return WrongCount(flag, kind_name, 3, v.size(), "ROLL PITCH YAW");
      return core::RotationRep(core::RpyRep{v[0], v[1], v[2], in_degrees});
    case core::RotationKind::kAxisAngle:
      if (v.size() != 4) return WrongCount(flag, kind_name, 4, v.size(), "X Y Z ANGLE");
      return core::RotationRep(core::AxisAngleRep{Eigen::Vector3d(v[0], v[1], v[2]), v[3], in_degrees});
    case core::RotationKind::kRotationVector:
      if (v.size() != 3) return WrongCount(flag, kind_name, 3, v.size(), "X Y Z, radians");
      return core::RotationRep(core::RotationVectorRep{Eigen::Vector3d(v[0], v[1], v[2])});
  }
  return core::InvalidArgument("unknown representation \"" + kind_name + "\"");
}

core::Status RunConvert(const ConvertOptions& options, std::ostream& out) {
  core::Result<core::RotationRep> input = ParseConvertInput(options.from, options.in_degrees);
  if (!input) return std::move(input).error();

  std::vector<core::RotationKind> kinds;
  if (options.to == "all") {
    kinds = {core::RotationKind::kMatrix, core::RotationKind::kQuaternion, core::RotationKind::kEuler,
             core::RotationKind::kRpy,    core::RotationKind::kAxisAngle,  core::RotationKind::kRotationVector};
  } else if (const std::optional<core::RotationKind> kind = core::ParseRotationKind(options.to)) {
    kinds = {*kind};
  } else {
    return core::InvalidArgument("unknown --to \"" + options.to +
                                 "\"; expected quaternion, matrix, euler, rpy, axis_angle, rotation_vector or all");
  }

  core::Result<core::Rotation> R = core::ToRotation(*input);
  if (!R) return std::move(R).error();
  // Print only once every conversion has succeeded, so a failure leaves stdout empty.
  std::ostringstream text;
  for (core::RotationKind kind : kinds) {
    bool gimbal_lock = false;
    core::Result<core::RotationRep> rep = core::FromRotation(*R, kind, options.sequence, options.out_degrees, &gimbal_lock);
    if (!rep) return std::move(rep).error();
    Print(*rep, gimbal_lock, NumberFormat{options.exact}, text);
  }
  out << text.str() << std::flush;
  return core::Ok{};
}

CLI::App* ConvertCommand::Register(CLI::App& parent) {
  CLI::App* app = parent.add_subcommand("convert", "Convert a rotation between representations");
  app->add_option("--from", options_.from, "The rotation: KIND then its values. KIND VALUES is one of:\n" + std::string(kUsageKinds))
      ->required()
      ->type_name("KIND VALUE...")
      ->expected(1, 10)
      ->allow_extra_args(false);
  app->add_option("--to", options_.to, "quaternion, matrix, euler, rpy, axis_angle, rotation_vector, or all")
      ->capture_default_str()
      ->check(CLI::IsMember({"quaternion", "matrix", "euler", "rpy", "axis_angle", "rotation_vector", "all"}));
  app->add_option("--sequence", options_.sequence,
                  "Euler sequence of the output, scipy style: upper case intrinsic (ZYX), lower case extrinsic (xyz)")
      ->capture_default_str();
  app->add_flag("--degrees,-d", degrees_, "Angles in degrees, both input and output (= --in-degrees --out-degrees)");
  app->add_flag("--in-degrees", options_.in_degrees, "Input angles (euler, rpy, axis_angle) in degrees");
  app->add_flag("--out-degrees", options_.out_degrees, "Output angles (euler, rpy, axis_angle) in degrees");
  app->add_flag("--exact", options_.exact,
                "Print every number in full (shortest text that reads back as the same double) instead of 12 "
                "significant digits");
  app->footer(
      "Conventions: Hamilton quaternions named w,x,y,z (output with w >= 0); rpy is "
      "R = Rz(yaw)·Ry(pitch)·Rx(roll); a rotation vector is always radians.\n"
      "Examples:\n"
      "  framegraph convert --from rpy 0.1 0.2 0.3 --to quaternion\n"
      "  framegraph convert --from quaternion 0.7071067811865476 0 0 0.7071067811865476 --to euler --sequence ZYX -d\n"
      "  framegraph convert --from euler xyz 90 0 45 --degrees --to all\n"
      "Exit status: 0 success, 1 invalid rotation or value, 2 usage error.");
  return app;
}

int ConvertCommand::Run() {
  ConvertOptions options = options_;
  if (degrees_) options.in_degrees = options.out_degrees = true;
  const core::Status status = RunConvert(options, std::cout);
  if (!status) {
    std::cerr << "framegraph convert: " << status.error().message << "\n";
    return 1;
  }
  return 0;
}

}  // namespace framegraph::cli
