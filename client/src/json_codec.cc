#include "framegraph/client/json_codec.h"

#include <cmath>
#include <cstdint>
#include <exception>
#include <set>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "framegraph/core/checks.h"
#include "framegraph/core/str_cat.h"
#include "framegraph/core/time.h"

namespace framegraph::client {
namespace {

using core::Error;
using core::ErrorCode;
using Json = nlohmann::json;
// Replies keep their keys in the order written ("ok" first), so they read well and compare
// byte for byte.
using OrderedJson = nlohmann::ordered_json;

// ---------------------------------------------------------------------------------------------
// Parsing. Inside this file a malformed line is reported by throwing LineError; ParseLine turns
// it into the Result. This keeps the grammar code linear; nothing escapes the file.

struct LineError {
  Error error;
};

[[noreturn]] void Fail(ErrorCode code, std::string message) {
  throw LineError{Error{code, std::move(message), core::ExtrapolationKind::kNone}};
}

std::string Quoted(std::string_view s) { return core::StrCat("\"", s, "\""); }

std::string FieldName(const std::string& path, std::string_view key) {
  return path.empty() ? std::string(key) : path + "." + std::string(key);
}

std::string_view TypeName(const Json& value) {
  switch (value.type()) {
    case Json::value_t::null: return "null";
    case Json::value_t::boolean: return "boolean";
    case Json::value_t::number_integer:
    case Json::value_t::number_unsigned:
    case Json::value_t::number_float: return "number";
    case Json::value_t::string: return "string";
    case Json::value_t::array: return "array";
    case Json::value_t::object: return "object";
    case Json::value_t::binary: return "binary";
    case Json::value_t::discarded: return "discarded";
  }
  return "unknown";
}

[[noreturn]] void FailType(const std::string& field, std::string_view expected, const Json& got) {
  Fail(ErrorCode::kParse, "field " + Quoted(field) + " must be " + std::string(expected) + ", got " +
                              std::string(TypeName(got)));
}

[[noreturn]] void Fail(Error error) { throw LineError{std::move(error)}; }

double AsNumber(const Json& value, const std::string& field) {
  if (!value.is_number()) FailType(field, "a number", value);
  const double d = value.get<double>();
  // JSON cannot spell NaN or infinity and the parser rejects overflowing literals, so this only
  // guards against a future parser that is more lenient; the text is core::Execute's, which
  // checks the same for requests from the DDS wire.
  if (core::Status s = core::CheckFinite(d, field); !s) Fail(std::move(s).error());
  return d;
}

core::TimePoint AsTime(const Json& value, const std::string& field) {
  core::Result<core::TimePoint> t = core::TimeFromSeconds(AsNumber(value, field), field);
  if (!t) Fail(std::move(t).error());
  return *t;
}

std::array<double, 3> AsNumberArray3(const Json& value, const std::string& field) {
  if (!value.is_array()) FailType(field, "an array of 3 numbers", value);
  if (value.size() != 3) {
    Fail(ErrorCode::kParse,
         "field " + Quoted(field) + " must hold exactly 3 numbers, got " + std::to_string(value.size()));
  }
  std::array<double, 3> out{};
  for (std::size_t i = 0; i < 3; ++i) out[i] = AsNumber(value[i], field + "[" + std::to_string(i) + "]");
  return out;
}

Eigen::Vector3d ToVector(const std::array<double, 3>& a) { return Eigen::Vector3d(a[0], a[1], a[2]); }

/// Reads the fields of one JSON object, remembering which were used, so that Finish() can reject
/// any field the grammar does not know.
class ObjectReader {
 public:
  ObjectReader(const Json& object, std::string path, std::string what)
      : object_(object), path_(std::move(path)), what_(std::move(what)) {
    if (!object_.is_object()) FailType(path_, "an object", object_);
  }

  bool Has(std::string_view key) const { return object_.contains(key); }

  const Json* Find(std::string_view key) {
    auto it = object_.find(key);
    if (it == object_.end()) return nullptr;
    used_.insert(std::string(key));
    return &*it;
  }
  const Json& Require(std::string_view key) {
    const Json* value = Find(key);
    if (value == nullptr) Fail(ErrorCode::kParse, "missing field " + Quoted(Field(key)) + Where());
    return *value;
  }

  std::string Field(std::string_view key) const { return FieldName(path_, key); }
  void set_what(std::string what) { what_ = std::move(what); }

  std::string RequiredString(std::string_view key) {
    const Json& value = Require(key);
    if (!value.is_string()) FailType(Field(key), "a string", value);
    return value.get<std::string>();
  }
  std::optional<std::string> OptionalString(std::string_view key) {
    const Json* value = Find(key);
    if (value == nullptr) return std::nullopt;
    if (!value->is_string()) FailType(Field(key), "a string", *value);
    return value->get<std::string>();
  }
  double RequiredNumber(std::string_view key) { return AsNumber(Require(key), Field(key)); }
  bool OptionalBool(std::string_view key, bool fallback) {
    const Json* value = Find(key);
    if (value == nullptr) return fallback;
    if (!value->is_boolean()) FailType(Field(key), "a boolean (true or false)", *value);
    return value->get<bool>();
  }
  core::TimePoint OptionalTime(std::string_view key) {
    const Json* value = Find(key);
    return value == nullptr ? core::kTimeZero : AsTime(*value, Field(key));
  }

  /// Rejects every field that was not read: a misspelt optional field must not pass silently.
  void Finish() const {
    for (const auto& [key, value] : object_.items()) {
      if (used_.count(key) == 0) Fail(ErrorCode::kParse, "unknown field " + Quoted(Field(key)) + Where());
    }
  }

 private:
  // " in lookup request" for top-level fields; nested field paths ("translation.z") say enough.
  std::string Where() const { return path_.empty() ? " in " + what_ : ""; }

  const Json& object_;
  std::string path_;
  std::string what_;
  std::set<std::string, std::less<>> used_;
};

Eigen::Vector3d ParseXyz(const Json& value, const std::string& field) {
  ObjectReader r(value, field, Quoted(field));
  Eigen::Vector3d v(r.RequiredNumber("x"), r.RequiredNumber("y"), r.RequiredNumber("z"));
  r.Finish();
  return v;
}

core::QuaternionWxyz ParseWxyz(const Json& value, const std::string& field) {
  ObjectReader r(value, field, Quoted(field));
  core::QuaternionWxyz q{r.RequiredNumber("w"), r.RequiredNumber("x"), r.RequiredNumber("y"),
                         r.RequiredNumber("z")};
  r.Finish();
  return q;
}

core::Request ParseSet(ObjectReader& r) {
  core::SetRequest s;
  s.parent = r.RequiredString("parent");
  s.child = r.RequiredString("child");
  s.stamp = r.OptionalTime("stamp");
  s.is_static = r.OptionalBool("static", false);
  if (const Json* t = r.Find("translation")) s.p_PoCo_P = ParseXyz(*t, r.Field("translation"));
  if (const Json* q = r.Find("rotation")) s.q_PC = ParseWxyz(*q, r.Field("rotation"));
  return s;
}

core::TransformQuery ParseQuery(ObjectReader& r) {
  core::TransformQuery q;
  q.target = r.RequiredString("target");
  q.source = r.RequiredString("source");
  const bool time_travel = r.Has("fixed") || r.Has("target_time") || r.Has("source_time");
  if (!time_travel) {
    q.time = r.OptionalTime("time");
    return q;
  }
  if (r.Has("time")) {
    Fail(ErrorCode::kParse,
         "field \"time\" cannot be combined with the time-travel fields \"target_time\", \"source_time\", "
         "\"fixed\"; give \"target_time\" instead");
  }
  core::TimeTravel travel;
  q.time = r.OptionalTime("target_time");
  travel.source_time = r.OptionalTime("source_time");
  if (!r.Has("fixed")) {
    Fail(ErrorCode::kParse,
         "missing field \"fixed\": a time-travel query (with \"target_time\" or \"source_time\") needs it");
  }
  travel.fixed = r.RequiredString("fixed");
  q.time_travel = std::move(travel);
  return q;
}

core::RotationRep ParseRep(const Json& value, const std::string& field) {
  if (!value.is_object()) FailType(field, "an object holding one rotation representation", value);
  if (value.size() != 1) {
    std::string keys;
    for (const auto& [key, v] : value.items()) keys += (keys.empty() ? "" : ", ") + Quoted(key);
    Fail(ErrorCode::kParse, "field " + Quoted(field) + " must hold exactly one representation (quaternion, matrix, "
                                "euler, rpy, axis_angle or rotation_vector), got " +
                                std::to_string(value.size()) + (keys.empty() ? "" : ": " + keys));
  }
  const std::string kind = value.begin().key();
  const Json& body = value.begin().value();
  const std::string sub = FieldName(field, kind);
  if (kind == "quaternion") return core::QuaternionRep{ParseWxyz(body, sub)};
  if (kind == "matrix") {
    if (!body.is_array()) FailType(sub, "an array of 3 rows of 3 numbers", body);
    if (body.size() != 3) {
      Fail(ErrorCode::kParse, "field " + Quoted(sub) + " must hold exactly 3 rows, got " + std::to_string(body.size()));
    }
    core::MatrixRep m;
    for (std::size_t i = 0; i < 3; ++i) m.rows[i] = AsNumberArray3(body[i], sub + "[" + std::to_string(i) + "]");
    return m;
  }
  if (kind == "euler") {
    ObjectReader r(body, sub, Quoted(sub));
    core::EulerRep e;
    e.sequence = r.RequiredString("sequence");
    e.angles = AsNumberArray3(r.Require("angles"), r.Field("angles"));
    e.degrees = r.OptionalBool("degrees", false);
    r.Finish();
    return e;
  }
  if (kind == "rpy") {
    ObjectReader r(body, sub, Quoted(sub));
    core::RpyRep e;
    e.roll = r.RequiredNumber("roll");
    e.pitch = r.RequiredNumber("pitch");
    e.yaw = r.RequiredNumber("yaw");
    e.degrees = r.OptionalBool("degrees", false);
    r.Finish();
    return e;
  }
  if (kind == "axis_angle") {
    ObjectReader r(body, sub, Quoted(sub));
    core::AxisAngleRep a;
    a.axis = ToVector(AsNumberArray3(r.Require("axis"), r.Field("axis")));
    a.angle = r.RequiredNumber("angle");
    a.degrees = r.OptionalBool("degrees", false);
    r.Finish();
    return a;
  }
  if (kind == "rotation_vector") return core::RotationVectorRep{ToVector(AsNumberArray3(body, sub))};
  Fail(ErrorCode::kParse, "field " + Quoted(field) + " has unknown representation " + Quoted(kind) +
                              "; expected quaternion, matrix, euler, rpy, axis_angle or rotation_vector");
}

core::Request ParseConvert(ObjectReader& r) {
  core::ConvertRequest c;
  c.from = ParseRep(r.Require("from"), "from");
  const std::string to = r.RequiredString("to");
  const std::optional<core::RotationKind> kind = core::ParseRotationKind(to);
  if (!kind) {
    Fail(ErrorCode::kParse, "field \"to\" must be one of quaternion, matrix, euler, rpy, axis_angle, "
                            "rotation_vector; got " + Quoted(to));
  }
  c.to = *kind;
  // Whether a sequence is needed (to euler) or wrong (any other target) is a value check that
  // Execute() makes, so the DDS path reports it the same way.
  c.sequence = r.OptionalString("sequence").value_or("");
  c.degrees = r.OptionalBool("degrees", false);
  return c;
}

// ---- algebra ----

// The optional output fields of every op answering with rotations: convert's `to` (default
// quaternion here), `sequence`, `degrees`.
core::RepOutput ParseOutput(ObjectReader& r) {
  core::RepOutput out;
  if (std::optional<std::string> to = r.OptionalString("to")) {
    const std::optional<core::RotationKind> kind = core::ParseRotationKind(*to);
    if (!kind) {
      Fail(ErrorCode::kParse, "field \"to\" must be one of quaternion, matrix, euler, rpy, axis_angle, "
                              "rotation_vector; got " + Quoted(*to));
    }
    out.to = *kind;
  }
  out.sequence = r.OptionalString("sequence").value_or("");
  out.degrees = r.OptionalBool("degrees", false);
  return out;
}

// A JSON array; its emptiness and size are value checks that Execute() makes (INVALID_ARGUMENT),
// so the DDS path refuses them with the same texts.
const Json& AsArray(const Json& value, const std::string& field, std::string_view of) {
  if (!value.is_array()) FailType(field, core::StrCat("an array of ", of), value);
  return value;
}

std::string Indexed(const std::string& field, std::size_t i) { return core::StrCat(field, "[", std::to_string(i), "]"); }

std::vector<double> ParseNumbers(const Json& value, const std::string& field) {
  const Json& a = AsArray(value, field, "numbers");
  std::vector<double> out;
  out.reserve(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) out.push_back(AsNumber(a[i], Indexed(field, i)));
  return out;
}

std::vector<core::RotationRep> ParseReps(const Json& value, const std::string& field) {
  const Json& a = AsArray(value, field, "rotations");
  std::vector<core::RotationRep> out;
  out.reserve(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) out.push_back(ParseRep(a[i], Indexed(field, i)));
  return out;
}

// POSE: {"translation":{x,y,z},"rotation":REP}, the shape the algebra's replies write.
core::PoseRep ParsePose(const Json& value, const std::string& field) {
  ObjectReader r(value, field, Quoted(field));
  core::PoseRep pose;
  pose.translation = ParseXyz(r.Require("translation"), r.Field("translation"));
  pose.rotation = ParseRep(r.Require("rotation"), r.Field("rotation"));
  r.Finish();
  return pose;
}

std::vector<core::PoseRep> ParsePoses(const Json& value, const std::string& field) {
  const Json& a = AsArray(value, field, "poses");
  std::vector<core::PoseRep> out;
  out.reserve(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) out.push_back(ParsePose(a[i], Indexed(field, i)));
  return out;
}

// compose and inverse take rotations or poses: exactly one of the two fields.
void RequireOneOf(ObjectReader& r, const std::string& op, std::string_view rotations, std::string_view poses) {
  if (r.Has(rotations) == r.Has(poses)) {
    Fail(ErrorCode::kParse, core::StrCat(op, " needs exactly one of ", Quoted(rotations), " (rotations) or ",
                                         Quoted(poses), " (poses)"));
  }
}

core::Request ParseCompose(ObjectReader& r) {
  RequireOneOf(r, "compose", "rotations", "poses");
  if (r.Has("rotations")) {
    core::ComposeRequest c;
    c.rotations = ParseReps(r.Require("rotations"), "rotations");
    c.output = ParseOutput(r);
    return c;
  }
  core::ComposePosesRequest c;
  c.poses = ParsePoses(r.Require("poses"), "poses");
  c.output = ParseOutput(r);
  return c;
}

core::Request ParseInverse(ObjectReader& r) {
  RequireOneOf(r, "inverse", "rotation", "pose");
  if (r.Has("rotation")) {
    core::InverseRequest c;
    c.rotation = ParseRep(r.Require("rotation"), "rotation");
    c.output = ParseOutput(r);
    return c;
  }
  core::InversePoseRequest c;
  c.pose = ParsePose(r.Require("pose"), "pose");
  c.output = ParseOutput(r);
  return c;
}

core::Request ParseApply(ObjectReader& r) {
  core::ApplyRequest c;
  c.rotation = ParseRep(r.Require("rotation"), "rotation");
  const Json& vectors = AsArray(r.Require("vectors"), "vectors", "[x,y,z] vectors");
  c.vectors.reserve(vectors.size());
  for (std::size_t i = 0; i < vectors.size(); ++i) c.vectors.push_back(ToVector(AsNumberArray3(vectors[i], Indexed("vectors", i))));
  return c;
}

core::Request ParseSlerp(ObjectReader& r) {
  core::SlerpRequest c;
  c.a = ParseRep(r.Require("a"), "a");
  c.b = ParseRep(r.Require("b"), "b");
  c.t = ParseNumbers(r.Require("t"), "t");
  c.output = ParseOutput(r);
  return c;
}

core::Request ParseAngle(ObjectReader& r) {
  core::AngleRequest c;
  c.a = ParseRep(r.Require("a"), "a");
  c.b = ParseRep(r.Require("b"), "b");
  return c;
}

core::Request ParseMean(ObjectReader& r) {
  core::MeanRequest c;
  c.rotations = ParseReps(r.Require("rotations"), "rotations");
  if (const Json* w = r.Find("weights")) c.weights = ParseNumbers(*w, "weights");
  c.output = ParseOutput(r);
  return c;
}

core::Request ParseInterpolate(ObjectReader& r) {
  core::InterpolateRequest c;
  c.a = ParsePose(r.Require("a"), "a");
  c.b = ParsePose(r.Require("b"), "b");
  c.t = ParseNumbers(r.Require("t"), "t");
  c.output = ParseOutput(r);
  return c;
}

core::Request ParseRequestObject(ObjectReader& r, const std::string& op) {
  if (op == "set") return ParseSet(r);
  if (op == "lookup") return core::LookupRequest{ParseQuery(r)};
  if (op == "can_transform") return core::CanTransformRequest{ParseQuery(r)};
  if (op == "transform_point") {
    core::TransformQuery query = ParseQuery(r);
    return core::TransformPointRequest{std::move(query), ParseXyz(r.Require("point"), "point")};
  }
  if (op == "transform_pose") {
    core::TransformQuery query = ParseQuery(r);
    ObjectReader p(r.Require("pose"), "pose", "\"pose\"");
    core::PoseInput in;
    in.position = ParseXyz(p.Require("position"), "pose.position");
    in.orientation = ParseWxyz(p.Require("orientation"), "pose.orientation");
    p.Finish();
    return core::TransformPointRequest{std::move(query), in};
  }
  if (op == "frames") return core::FramesRequest{};
  if (op == "convert") return ParseConvert(r);
  if (op == "compose") return ParseCompose(r);
  if (op == "inverse") return ParseInverse(r);
  if (op == "apply") return ParseApply(r);
  if (op == "slerp") return ParseSlerp(r);
  if (op == "angle") return ParseAngle(r);
  if (op == "mean") return ParseMean(r);
  if (op == "interpolate") return ParseInterpolate(r);
  Fail(ErrorCode::kParse, "unknown op " + Quoted(op) +
                              "; expected set, lookup, can_transform, transform_point, transform_pose, frames, convert, "
                              "compose, inverse, apply, slerp, angle, mean or interpolate");
}

// Rejects duplicate keys, which nlohmann would otherwise resolve silently (last one wins).
class DuplicateKeyGuard {
 public:
  bool operator()(int /*depth*/, Json::parse_event_t event, Json& parsed) {
    switch (event) {
      case Json::parse_event_t::object_start: keys_.emplace_back(); break;
      case Json::parse_event_t::object_end:
        if (!keys_.empty()) keys_.pop_back();
        break;
      case Json::parse_event_t::key: {
        const std::string& key = parsed.get_ref<const std::string&>();
        if (!keys_.empty() && !keys_.back().insert(key).second) {
          Fail(ErrorCode::kParse, "duplicate field " + Quoted(key));
        }
        break;
      }
      default: break;
    }
    return true;
  }

 private:
  std::vector<std::set<std::string>> keys_;
};

bool IsBlank(std::string_view s) { return s.find_first_not_of(" \t\r\n\f\v") == std::string_view::npos; }

// ---------------------------------------------------------------------------------------------
// The id's own text. The parser turns 123456789012345678901234567890 into a double (it does not
// fit 64 bits), "\u0041" into "A" and 1E2 into 100.0, so dumping the parsed id would not echo
// what the client sent. Instead the id's text is cut out of the line itself; that takes only a
// scanner for the top level of an object the parser has already accepted as valid JSON.

std::size_t SkipSpace(std::string_view s, std::size_t i) {
  while (i < s.size() && (s[i] == ' ' || s[i] == '\t' || s[i] == '\n' || s[i] == '\r')) ++i;
  return i;
}

// s[i] is the opening quote; returns the index after the closing one.
std::size_t SkipString(std::string_view s, std::size_t i) {
  for (++i; i < s.size(); ++i) {
    if (s[i] == '\\') {
      ++i;  // the escaped character, whatever it is
    } else if (s[i] == '"') {
      return i + 1;
    }
  }
  return s.size();
}

// s[i] starts a value; returns the index after it.
std::size_t SkipValue(std::string_view s, std::size_t i) {
  if (i >= s.size()) return s.size();
  if (s[i] == '"') return SkipString(s, i);
  if (s[i] == '{' || s[i] == '[') {
    int depth = 0;
    while (i < s.size()) {
      const char c = s[i];
      if (c == '"') {
        i = SkipString(s, i);
        continue;
      }
      if (c == '{' || c == '[') {
        ++depth;
      } else if ((c == '}' || c == ']') && --depth == 0) {
        return i + 1;
      }
      ++i;
    }
    return s.size();
  }
  // A number or a literal: up to the next structural character or space.
  while (i < s.size() && std::string_view(",}] \t\r\n").find(s[i]) == std::string_view::npos) ++i;
  return i;
}

// The exact text of the value of top-level member `key` in `object`, which the parser accepted as
// a JSON object; nullopt if it is not there (or the scanner and the parser ever disagreed).
std::optional<std::string_view> MemberText(std::string_view object, std::string_view key) {
  std::size_t i = 0;
  if (object.substr(0, 3) == "\xEF\xBB\xBF") i = 3;  // a UTF-8 byte order mark, which the parser skips
  i = SkipSpace(object, i);
  if (i >= object.size() || object[i] != '{') return std::nullopt;
  i = SkipSpace(object, i + 1);
  while (i < object.size() && object[i] == '"') {
    const std::size_t key_end = SkipString(object, i);
    const std::string_view raw_key = object.substr(i, key_end - i);
    // A key with escapes ("\u0069d") is decoded by the parser; a plain one is its own text.
    bool is_key = false;
    if (raw_key.find('\\') == std::string_view::npos) {
      is_key = raw_key.size() >= 2 && raw_key.substr(1, raw_key.size() - 2) == key;
    } else {
      const Json decoded = Json::parse(raw_key, nullptr, /*allow_exceptions=*/false);
      is_key = decoded.is_string() && decoded.get_ref<const std::string&>() == key;
    }
    i = SkipSpace(object, key_end);
    if (i >= object.size() || object[i] != ':') return std::nullopt;
    i = SkipSpace(object, i + 1);
    const std::size_t value_end = SkipValue(object, i);
    if (is_key) return object.substr(i, value_end - i);
    i = SkipSpace(object, value_end);
    if (i >= object.size() || object[i] != ',') return std::nullopt;
    i = SkipSpace(object, i + 1);
  }
  return std::nullopt;
}

// ---------------------------------------------------------------------------------------------
// Formatting.

// Builds reply JSON, noting any non-finite number (JSON would print it as null).
class Writer {
 public:
  OrderedJson Num(double v) {
    if (!std::isfinite(v)) non_finite_ = true;
    return v == 0 ? 0.0 : v;  // prints -0 as 0
  }
  OrderedJson Seconds(core::TimePoint t) {
    // ns / 1e9 is one correctly rounded division: 1.25 s prints as 1.25, not 1.2500000000000002.
    return Num(static_cast<double>(core::ToNanoseconds(t)) / 1e9);
  }
  OrderedJson Xyz(const Eigen::Vector3d& v) { return OrderedJson{{"x", Num(v.x())}, {"y", Num(v.y())}, {"z", Num(v.z())}}; }
  OrderedJson Wxyz(double w, double x, double y, double z) {
    return OrderedJson{{"w", Num(w)}, {"x", Num(x)}, {"y", Num(y)}, {"z", Num(z)}};
  }
  OrderedJson Quaternion(const core::Rotation& R) {
    const Eigen::Quaterniond& q = R.quaternion();
    return Wxyz(q.w(), q.x(), q.y(), q.z());
  }
  OrderedJson Array3(double a, double b, double c) {
    OrderedJson out = OrderedJson::array();
    out.push_back(Num(a));
    out.push_back(Num(b));
    out.push_back(Num(c));
    return out;
  }

  OrderedJson Rep(const core::RotationRep& rep) {
    return std::visit(
        [this](const auto& r) -> OrderedJson {
          using T = std::decay_t<decltype(r)>;
          OrderedJson out = OrderedJson::object();
          if constexpr (std::is_same_v<T, core::QuaternionRep>) {
            out["quaternion"] = Wxyz(r.q.w, r.q.x, r.q.y, r.q.z);
          } else if constexpr (std::is_same_v<T, core::MatrixRep>) {
            OrderedJson rows = OrderedJson::array();
            for (const auto& row : r.rows) rows.push_back(Array3(row[0], row[1], row[2]));
            out["matrix"] = std::move(rows);
          } else if constexpr (std::is_same_v<T, core::EulerRep>) {
            out["euler"] = OrderedJson{{"sequence", r.sequence},
                                       {"angles", Array3(r.angles[0], r.angles[1], r.angles[2])},
                                       {"degrees", r.degrees}};
          } else if constexpr (std::is_same_v<T, core::RpyRep>) {
            out["rpy"] = OrderedJson{
                {"roll", Num(r.roll)}, {"pitch", Num(r.pitch)}, {"yaw", Num(r.yaw)}, {"degrees", r.degrees}};
          } else if constexpr (std::is_same_v<T, core::AxisAngleRep>) {
            out["axis_angle"] = OrderedJson{{"axis", Array3(r.axis.x(), r.axis.y(), r.axis.z())},
                                            {"angle", Num(r.angle)},
                                            {"degrees", r.degrees}};
          } else {
            static_assert(std::is_same_v<T, core::RotationVectorRep>);
            const Eigen::Vector3d& v = r.rotation_vector;
            out["rotation_vector"] = Array3(v.x(), v.y(), v.z());
          }
          return out;
        },
        rep);
  }

  OrderedJson Pose(const core::PoseResult& pose) {
    return OrderedJson{{"translation", Xyz(pose.translation)}, {"rotation", Rep(pose.rotation.result)}};
  }
  // A list result's gimbal-lock flags, one per item, written only when one is set (as convert
  // writes its flag only when set).
  template <typename T, typename Flag>
  static void GimbalLocks(const std::vector<T>& items, Flag flag, OrderedJson& out) {
    bool any = false;
    for (const T& item : items) any = any || flag(item);
    if (!any) return;
    OrderedJson flags = OrderedJson::array();
    for (const T& item : items) flags.push_back(flag(item));
    out["gimbal_lock"] = std::move(flags);
  }

  static OrderedJson ErrorBody(const Error& e) {
    OrderedJson body{{"code", std::string(core::ToString(e.code))}, {"message", e.message}};
    if (e.extrapolation != core::ExtrapolationKind::kNone) {
      body["detail"] = std::string(core::ToString(e.extrapolation));
    }
    return body;
  }

  // Adds the payload of `reply` to `out`, which already holds "ok" (and "id").
  void Payload(const core::Reply& reply, OrderedJson& out) {
    struct Visitor {
      Writer& w;
      OrderedJson& out;
      void operator()(const Error& e) const { out["error"] = ErrorBody(e); }
      void operator()(const core::SetReply&) const {}
      void operator()(const core::LookupReply& r) const {
        out["stamp"] = w.Seconds(r.transform.stamp);
        out["translation"] = w.Xyz(r.transform.X_target_source.translation());
        out["rotation"] = w.Quaternion(r.transform.X_target_source.rotation());
      }
      void operator()(const core::CanTransformReply& r) const {
        out["possible"] = r.possible();
        if (r.reason) {
          out["reason"] = r.reason->message;
          out["reason_code"] = std::string(core::ToString(r.reason->code));
          if (r.reason->extrapolation != core::ExtrapolationKind::kNone) {
            out["reason_detail"] = std::string(core::ToString(r.reason->extrapolation));
          }
        }
      }
      void operator()(const core::TransformPointReply& r) const {
        out["stamp"] = w.Seconds(r.stamp);
        if (const auto* pose = std::get_if<core::PoseOutput>(&r.output)) {
          out["pose"] = OrderedJson{{"position", w.Xyz(pose->position)}, {"orientation", w.Quaternion(pose->orientation)}};
        } else {
          out["point"] = w.Xyz(std::get<Eigen::Vector3d>(r.output));
        }
      }
      void operator()(const core::FramesReply& r) const {
        OrderedJson frames = OrderedJson::array();
        for (const core::FrameInfo& f : r.frames) {
          frames.push_back(OrderedJson{{"name", f.name},
                                       {"parent", f.parent.empty() ? OrderedJson(nullptr) : OrderedJson(f.parent)},
                                       {"static", f.is_static},
                                       {"latest_stamp", w.Seconds(f.latest_stamp)}});
        }
        out["frames"] = std::move(frames);
      }
      void operator()(const core::ConvertReply& r) const {
        out["result"] = w.Rep(r.result);
        if (r.gimbal_lock) out["gimbal_lock"] = true;
      }
      void operator()(const core::RotationListReply& r) const {
        OrderedJson results = OrderedJson::array();
        for (const core::ConvertReply& c : r.results) results.push_back(w.Rep(c.result));
        out["results"] = std::move(results);
        GimbalLocks(r.results, [](const core::ConvertReply& c) { return c.gimbal_lock; }, out);
      }
      void operator()(const core::VectorsReply& r) const {
        OrderedJson vectors = OrderedJson::array();
        for (const Eigen::Vector3d& v : r.vectors) vectors.push_back(w.Array3(v.x(), v.y(), v.z()));
        out["vectors"] = std::move(vectors);
      }
      void operator()(const core::AngleReply& r) const { out["angle"] = w.Num(r.angle_rad); }
      void operator()(const core::PoseReply& r) const {
        out["pose"] = w.Pose(r.pose);
        if (r.pose.rotation.gimbal_lock) out["gimbal_lock"] = true;
      }
      void operator()(const core::PoseListReply& r) const {
        OrderedJson poses = OrderedJson::array();
        for (const core::PoseResult& p : r.poses) poses.push_back(w.Pose(p));
        out["poses"] = std::move(poses);
        GimbalLocks(r.poses, [](const core::PoseResult& p) { return p.rotation.gimbal_lock; }, out);
      }
    };
    std::visit(Visitor{*this, out}, reply);
  }

  bool non_finite() const { return non_finite_; }

 private:
  bool non_finite_ = false;
};

OrderedJson Envelope(bool ok) {
  OrderedJson out = OrderedJson::object();
  out["ok"] = ok;
  return out;
}

constexpr auto kDumpIndent = -1;
constexpr char kDumpIndentChar = ' ';
constexpr bool kDumpEnsureAscii = false;

// `replace`: invalid UTF-8 in a frame name or message must not throw out of the formatter.
std::string Dump(const OrderedJson& j) {
  return j.dump(kDumpIndent, kDumpIndentChar, kDumpEnsureAscii, OrderedJson::error_handler_t::replace);
}

// The reply line: `body` (which starts {"ok":true or {"ok":false) with "id" right after "ok".
// The id is spliced in as text, so it comes back exactly as the request spelled it. It is JSON
// text from ParseLine; anything else a caller passes (not a JSON string or number) is echoed as
// a string.
std::string WithId(std::string body, const std::optional<std::string>& id) {
  if (!id) return body;
  const Json parsed = Json::parse(*id, nullptr, /*allow_exceptions=*/false);
  const std::string text = !parsed.is_discarded() && (parsed.is_string() || parsed.is_number())
                               ? *id
                               : Dump(OrderedJson(*id));
  const std::size_t after_ok = body.find_first_of(",}");  // {"ok":true is always first
  body.insert(after_ok, core::StrCat(",\"id\":", text));
  return body;
}

}  // namespace

ParsedLine ParseLine(std::string_view line) {
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  if (IsBlank(line)) {
    return ParsedLine{std::nullopt, Error{ErrorCode::kParse, "empty line: every line must hold one JSON request object",
                                          core::ExtrapolationKind::kNone}};
  }
  std::optional<std::string> id;
  try {
    Json document;
    try {
      document = Json::parse(line.begin(), line.end(), DuplicateKeyGuard{});
    } catch (const Json::parse_error& e) {
      // e.what() is "[json.exception.parse_error.101] parse error at line 1, column 5: ...".
      std::string what = e.what();
      if (const auto pos = what.find("] "); pos != std::string::npos) what.erase(0, pos + 2);
      Fail(ErrorCode::kParse, "not valid JSON: " + what);
    }
    if (!document.is_object()) {
      Fail(ErrorCode::kParse, "a request must be a JSON object, got " + std::string(TypeName(document)));
    }
    ObjectReader reader(document, "", "request");
    if (const Json* id_value = reader.Find("id")) {
      if (!id_value->is_string() && !id_value->is_number()) FailType("id", "a string or a number", *id_value);
      const std::optional<std::string_view> text = MemberText(line, "id");
      id = text ? std::string(*text) : id_value->dump(-1, ' ', false, Json::error_handler_t::replace);
    }
    const Json& op = reader.Require("op");
    if (!op.is_string()) FailType("op", "a string", op);
    reader.set_what(op.get<std::string>() + " request");
    core::Request request = ParseRequestObject(reader, op.get<std::string>());
    reader.Finish();
    return ParsedLine{std::move(id), std::move(request)};
  } catch (const LineError& e) {
    return ParsedLine{std::move(id), e.error};
  } catch (const std::exception& e) {
    // Defensive barrier: a library exception must become an error reply, never end the stream.
    return ParsedLine{std::move(id), Error{ErrorCode::kParse, std::string("request not understood: ") + e.what(),
                                           core::ExtrapolationKind::kNone}};
  }
}

core::Result<core::Request> ParseRequestLine(std::string_view line) { return ParseLine(line).request; }

std::string FormatReply(const core::Reply& reply, const std::optional<std::string>& id) {
  Writer writer;
  OrderedJson out = Envelope(!core::IsError(reply));
  writer.Payload(reply, out);
  if (writer.non_finite()) {
    // Execute() keeps replies finite; this guards the contract (JSON has no NaN) if it ever did not.
    OrderedJson error = Envelope(false);
    error["error"] = Writer::ErrorBody(
        core::InvalidArgument("the reply holds a non-finite number, which JSON cannot represent"));
    return WithId(Dump(error), id);
  }
  return WithId(Dump(out), id);
}

}  // namespace framegraph::client
