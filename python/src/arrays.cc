// Conversions and rotation algebra over numpy arrays, with no DDS. Every element goes through the
// same core functions as the contract's `convert` op (core::ToRotation / core::FromRotation), so
// an array conversion gives, element by element, the numbers `batch --local` prints.
//
// Array layouts (the last axes; any leading shape, including none, is kept):
//   quaternion       (..., 4)    w, x, y, z (Hamilton; any non-zero norm in, unit with w >= 0 out)
//   matrix           (..., 3, 3) R, columns are the rotated frame's axes
//   euler            (..., 3)    angles of `sequence` (scipy's notation: "ZYX" intrinsic, "xyz" extrinsic)
//   rpy              (..., 3)    roll, pitch, yaw: R = Rz(yaw)·Ry(pitch)·Rx(roll)
//   axis_angle       (..., 4)    axis x, y, z (any non-zero length in, unit out), angle
//   rotation_vector  (..., 3)    θ·u, radians

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include <pybind11/stl.h>

#include "common.h"
#include "framegraph/core/requests.h"
#include "framegraph/core/rotation.h"
#include "framegraph/core/str_cat.h"

namespace framegraph::python {
namespace {

using core::Rotation;
using core::RotationKind;
using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

// Trailing shape of each representation.
std::vector<py::ssize_t> TrailingShape(RotationKind kind) {
  switch (kind) {
    case RotationKind::kQuaternion: return {4};
    case RotationKind::kMatrix: return {3, 3};
    case RotationKind::kEuler: return {3};
    case RotationKind::kRpy: return {3};
    case RotationKind::kAxisAngle: return {4};
    case RotationKind::kRotationVector: return {3};
  }
  return {};
}

RotationKind KindArgument(const std::string& name, std::string_view field) {
  const std::optional<RotationKind> kind = core::ParseRotationKind(name);
  if (!kind) {
    RaiseInvalidArgument(core::StrCat("field \"", field, "\" must be one of quaternion, matrix, euler, rpy, axis_angle, "
                                      "rotation_vector, got \"", name, "\""));
  }
  return *kind;
}

std::string ShapeText(const py::array& a) {
  std::string out = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) {
    if (i > 0) out += ", ";
    out += std::to_string(a.shape(i));
  }
  return out + (a.ndim() == 1 ? ",)" : ")");
}

// A batch of rotations and the leading shape they came in.
struct Rotations {
  std::vector<Rotation> items;
  std::vector<py::ssize_t> leading;
};

// Reads `values` as rotations of `kind`. Errors name the field and the element:
// `field "a[3]": quaternion norm 0 is below 1e-12` (the element's index in the flattened batch).
Rotations ReadRotations(const DoubleArray& values, RotationKind kind, const std::string& sequence, bool degrees,
                        std::string_view field) {
  const std::vector<py::ssize_t> trailing = TrailingShape(kind);
  const auto nt = static_cast<py::ssize_t>(trailing.size());
  bool shape_ok = values.ndim() >= nt;
  for (py::ssize_t i = 0; shape_ok && i < nt; ++i) {
    shape_ok = values.shape(values.ndim() - nt + i) == trailing[static_cast<std::size_t>(i)];
  }
  if (!shape_ok) {
    RaiseInvalidArgument(core::StrCat("field \"", field, "\" must have shape (..., ",
                                      kind == RotationKind::kMatrix ? "3, 3" : std::to_string(trailing[0]), ") for ",
                                      core::ToString(kind), ", got ", ShapeText(values)));
  }
  if (kind == RotationKind::kEuler) Take(core::EulerSequence::Parse(sequence));
  Rotations out;
  out.leading.assign(values.shape(), values.shape() + values.ndim() - nt);
  const py::ssize_t stride = kind == RotationKind::kMatrix ? 9 : trailing[0];
  const py::ssize_t n = values.size() / stride;
  out.items.reserve(static_cast<std::size_t>(n));
  const double* data = values.data();
  for (py::ssize_t i = 0; i < n; ++i) {
    const double* v = data + i * stride;
    // The common unit-free kinds call the Rotation factory ToRotation would call, without the
    // representation variant around it (the same numbers, about twice as fast).
    core::Result<Rotation> direct = core::InvalidArgument("");
    if (kind == RotationKind::kQuaternion) {
      direct = Rotation::FromQuaternion(v[0], v[1], v[2], v[3]);
    } else if (kind == RotationKind::kMatrix) {
      direct = Rotation::FromMatrix(Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(v));
    } else if (kind == RotationKind::kRotationVector) {
      direct = Rotation::FromRotationVector(Eigen::Vector3d(v[0], v[1], v[2]));
    }
    if (direct.ok()) {
      out.items.push_back(*direct);
      continue;
    }
    core::RotationRep rep;
    switch (kind) {
      case RotationKind::kQuaternion: rep = core::QuaternionRep{{v[0], v[1], v[2], v[3]}}; break;
      case RotationKind::kMatrix: {
        core::MatrixRep m;
        for (std::size_t r = 0; r < 3; ++r) {
          for (std::size_t c = 0; c < 3; ++c) m.rows[r][c] = v[r * 3 + c];
        }
        rep = m;
        break;
      }
      case RotationKind::kEuler: rep = core::EulerRep{sequence, {v[0], v[1], v[2]}, degrees}; break;
      case RotationKind::kRpy: rep = core::RpyRep{v[0], v[1], v[2], degrees}; break;
      case RotationKind::kAxisAngle: rep = core::AxisAngleRep{Eigen::Vector3d(v[0], v[1], v[2]), v[3], degrees}; break;
      case RotationKind::kRotationVector: rep = core::RotationVectorRep{Eigen::Vector3d(v[0], v[1], v[2])}; break;
    }
    core::Result<Rotation> R = core::ToRotation(rep);
    if (!R) {
      core::Error error = std::move(R).error();
      error.message = core::StrCat("field \"", field, "[", std::to_string(i), "]\": ", error.message);
      Raise(error);
    }
    out.items.push_back(*R);
  }
  return out;
}

// Writes `rotations` as `kind`, in the leading shape given.
py::array WriteRotations(const std::vector<Rotation>& rotations, const std::vector<py::ssize_t>& leading,
                         RotationKind kind, const std::string& sequence, bool degrees) {
  std::vector<py::ssize_t> shape = leading;
  for (py::ssize_t d : TrailingShape(kind)) shape.push_back(d);
  DoubleArray out(shape);
  double* data = out.mutable_data();
  const py::ssize_t stride = kind == RotationKind::kMatrix ? 9 : TrailingShape(kind)[0];
  if (kind == RotationKind::kEuler) Take(core::EulerSequence::Parse(sequence));
  for (std::size_t i = 0; i < rotations.size(); ++i) {
    double* v = data + static_cast<py::ssize_t>(i) * stride;
    // As in ReadRotations: what FromRotation returns for these kinds, without the variant.
    if (kind == RotationKind::kQuaternion) {
      const Eigen::Quaterniond& q = rotations[i].quaternion();
      v[0] = q.w(), v[1] = q.x(), v[2] = q.y(), v[3] = q.z();
      continue;
    }
    if (kind == RotationKind::kMatrix) {
      Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> m(v);
      m = rotations[i].ToMatrix();
      continue;
    }
    if (kind == RotationKind::kRotationVector) {
      Eigen::Map<Eigen::Vector3d> rv(v);
      rv = rotations[i].ToRotationVector();
      continue;
    }
    const core::RotationRep rep = Take(core::FromRotation(rotations[i], kind, sequence, degrees));
    std::visit(
        [v](const auto& r) {
          using T = std::decay_t<decltype(r)>;
          if constexpr (std::is_same_v<T, core::QuaternionRep>) {
            v[0] = r.q.w, v[1] = r.q.x, v[2] = r.q.y, v[3] = r.q.z;
          } else if constexpr (std::is_same_v<T, core::MatrixRep>) {
            for (std::size_t row = 0; row < 3; ++row) {
              for (std::size_t col = 0; col < 3; ++col) v[row * 3 + col] = r.rows[row][col];
            }
          } else if constexpr (std::is_same_v<T, core::EulerRep>) {
            v[0] = r.angles[0], v[1] = r.angles[1], v[2] = r.angles[2];
          } else if constexpr (std::is_same_v<T, core::RpyRep>) {
            v[0] = r.roll, v[1] = r.pitch, v[2] = r.yaw;
          } else if constexpr (std::is_same_v<T, core::AxisAngleRep>) {
            v[0] = r.axis.x(), v[1] = r.axis.y(), v[2] = r.axis.z(), v[3] = r.angle;
          } else {
            static_assert(std::is_same_v<T, core::RotationVectorRep>);
            v[0] = r.rotation_vector.x(), v[1] = r.rotation_vector.y(), v[2] = r.rotation_vector.z();
          }
        },
        rep);
  }
  return out;
}

// How a function reads its rotation arguments and writes its results: one representation for
// both (`kind`, `sequence`, `degrees`), as the contract's algebra ops default to quaternions.
struct Representation {
  RotationKind kind = RotationKind::kQuaternion;
  std::string sequence;
  bool degrees = false;
};

Representation RepresentationArgument(const std::string& kind, const std::optional<std::string>& sequence,
                                      bool degrees) {
  Representation r{KindArgument(kind, "kind"), sequence.value_or(""), degrees};
  if (r.kind == RotationKind::kEuler && !sequence) {
    RaiseInvalidArgument("field \"sequence\" is required for euler (e.g. \"ZYX\" or \"xyz\")");
  }
  if (r.kind != RotationKind::kEuler && sequence) {
    RaiseInvalidArgument(core::StrCat("field \"sequence\" is only for euler, not ", core::ToString(r.kind)));
  }
  return r;
}

Rotations Read(const DoubleArray& values, const Representation& rep, std::string_view field) {
  return ReadRotations(values, rep.kind, rep.sequence, rep.degrees, field);
}
py::array Write(const std::vector<Rotation>& rotations, const std::vector<py::ssize_t>& leading,
                const Representation& rep) {
  return WriteRotations(rotations, leading, rep.kind, rep.sequence, rep.degrees);
}

// Element i of a batch of n or of a single item (numpy-style broadcasting of a size-1 batch).
template <typename T>
const T& Broadcast(const std::vector<T>& items, std::size_t i) {
  return items.size() == 1 ? items[0] : items[i];
}

// The leading shape of a pairwise result: the larger batch's; the two must be equal or one single.
std::vector<py::ssize_t> PairShape(const Rotations& a, const Rotations& b, std::string_view what) {
  if (a.items.size() == b.items.size()) return a.leading.size() >= b.leading.size() ? a.leading : b.leading;
  if (a.items.size() == 1) return b.leading;
  if (b.items.size() == 1) return a.leading;
  RaiseInvalidArgument(core::StrCat(what, ": batches of ", std::to_string(a.items.size()), " and ",
                                    std::to_string(b.items.size()), " rotations do not broadcast (equal sizes or one)"));
}

void RequireNonEmpty(const Rotations& r, std::string_view field) {
  if (r.items.empty()) RaiseInvalidArgument(core::StrCat("field \"", field, "\" must hold at least one rotation, got none"));
}

// The two operands of a pairwise function (compose, angle), read and checked, and the shape of
// its result.
struct Pair {
  Representation rep;
  Rotations a;
  Rotations b;
  std::vector<py::ssize_t> shape;
  std::size_t size() const { return std::max(a.items.size(), b.items.size()); }
};

Pair ReadPair(const DoubleArray& a, const DoubleArray& b, const std::string& kind,
              const std::optional<std::string>& sequence, bool degrees, std::string_view what) {
  Pair p{RepresentationArgument(kind, sequence, degrees), {}, {}, {}};
  p.a = Read(a, p.rep, "a");
  p.b = Read(b, p.rep, "b");
  RequireNonEmpty(p.a, "a");
  RequireNonEmpty(p.b, "b");
  p.shape = PairShape(p.a, p.b, what);
  return p;
}

}  // namespace

void BindArrays(py::module_& m) {
  m.def(
      "convert",
      [](const DoubleArray& values, const std::string& from, const std::string& to,
         const std::optional<std::string>& sequence, const std::optional<std::string>& to_sequence, bool degrees,
         const std::optional<bool>& to_degrees) {
        const RotationKind from_kind = KindArgument(from, "from");
        const RotationKind to_kind = KindArgument(to, "to");
        if (from_kind == RotationKind::kEuler && !sequence) {
          RaiseInvalidArgument("field \"sequence\" is required to read euler angles (e.g. \"ZYX\" or \"xyz\")");
        }
        const std::optional<std::string> out_sequence =
            to_sequence ? to_sequence : (from_kind == RotationKind::kEuler ? sequence : std::nullopt);
        if (to_kind == RotationKind::kEuler && !out_sequence) {
          RaiseInvalidArgument("field \"to_sequence\" is required to write euler angles (e.g. \"ZYX\" or \"xyz\")");
        }
        Rotations rotations = ReadRotations(values, from_kind, sequence.value_or(""), degrees, "values");
        return WriteRotations(rotations.items, rotations.leading, to_kind, out_sequence.value_or(""),
                              to_degrees.value_or(degrees));
      },
      py::arg("values"), py::arg("from_"), py::arg("to"), py::kw_only(), py::arg("sequence") = py::none(),
      py::arg("to_sequence") = py::none(), py::arg("degrees") = false, py::arg("to_degrees") = py::none());

  m.def(
      "compose",
      [](const DoubleArray& a, const DoubleArray& b, const std::string& kind, const std::optional<std::string>& sequence,
         bool degrees) {
        const Pair p = ReadPair(a, b, kind, sequence, degrees, "compose");
        std::vector<Rotation> out(p.size());
        for (std::size_t i = 0; i < out.size(); ++i) {
          // Renormalised (MakeUnchecked keeps the product's norm drift out of every result).
          out[i] =
              Rotation::MakeUnchecked((Broadcast(p.a.items, i) * Broadcast(p.b.items, i)).quaternion().normalized());
        }
        return Write(out, p.shape, p.rep);
      },
      py::arg("a"), py::arg("b"), py::kw_only(), py::arg("kind") = "quaternion", py::arg("sequence") = py::none(),
      py::arg("degrees") = false);

  m.def(
      "inverse",
      [](const DoubleArray& a, const std::string& kind, const std::optional<std::string>& sequence, bool degrees) {
        const Representation rep = RepresentationArgument(kind, sequence, degrees);
        Rotations ra = Read(a, rep, "rotations");
        for (Rotation& R : ra.items) R = R.inverse();
        return Write(ra.items, ra.leading, rep);
      },
      py::arg("rotations"), py::kw_only(), py::arg("kind") = "quaternion", py::arg("sequence") = py::none(),
      py::arg("degrees") = false);

  m.def(
      "apply",
      [](const DoubleArray& a, const DoubleArray& vectors, const std::string& kind,
         const std::optional<std::string>& sequence, bool degrees) {
        const Representation rep = RepresentationArgument(kind, sequence, degrees);
        const Rotations ra = Read(a, rep, "rotations");
        RequireNonEmpty(ra, "rotations");
        if (vectors.ndim() < 1 || vectors.shape(vectors.ndim() - 1) != 3) {
          RaiseInvalidArgument(core::StrCat("field \"vectors\" must have shape (..., 3), got ", ShapeText(vectors)));
        }
        const std::size_t nv = static_cast<std::size_t>(vectors.size() / 3);
        const double* v = vectors.data();
        for (py::ssize_t i = 0; i < vectors.size(); ++i) {
          if (!std::isfinite(v[i])) {
            RaiseInvalidArgument(core::StrCat("field \"vectors[", std::to_string(i / 3), "]\" must be finite, got ",
                                              std::to_string(v[i])));
          }
        }
        if (ra.items.size() != 1 && nv != 1 && ra.items.size() != nv) {
          RaiseInvalidArgument(core::StrCat("apply: ", std::to_string(ra.items.size()), " rotations and ",
                                            std::to_string(nv), " vectors do not broadcast (equal sizes or one)"));
        }
        const std::size_t n = std::max(ra.items.size(), nv);
        std::vector<py::ssize_t> shape;
        if (nv == n && vectors.ndim() - 1 >= static_cast<py::ssize_t>(ra.leading.size())) {
          shape.assign(vectors.shape(), vectors.shape() + vectors.ndim() - 1);
        } else {
          shape = ra.leading;
        }
        shape.push_back(3);
        DoubleArray out(shape);
        double* o = out.mutable_data();
        for (std::size_t i = 0; i < n; ++i) {
          const double* vi = v + (nv == 1 ? 0 : 3 * i);
          const Eigen::Vector3d r = Broadcast(ra.items, i) * Eigen::Vector3d(vi[0], vi[1], vi[2]);
          o[3 * i] = r.x(), o[3 * i + 1] = r.y(), o[3 * i + 2] = r.z();
        }
        return py::array(std::move(out));
      },
      py::arg("rotations"), py::arg("vectors"), py::kw_only(), py::arg("kind") = "quaternion",
      py::arg("sequence") = py::none(), py::arg("degrees") = false);

  m.def(
      "slerp",
      [](const DoubleArray& a, const DoubleArray& b, const DoubleArray& t, const std::string& kind,
         const std::optional<std::string>& sequence, bool degrees) {
        const Representation rep = RepresentationArgument(kind, sequence, degrees);
        const Rotations ra = Read(a, rep, "a");
        const Rotations rb = Read(b, rep, "b");
        if (ra.items.size() != 1 || rb.items.size() != 1) {
          RaiseInvalidArgument("slerp: \"a\" and \"b\" must each be one rotation");
        }
        std::vector<Rotation> out(static_cast<std::size_t>(t.size()));
        for (py::ssize_t i = 0; i < t.size(); ++i) {
          const double f = t.data()[i];
          if (!(f >= 0 && f <= 1)) {
            RaiseInvalidArgument(core::StrCat("field \"t[", std::to_string(i), "]\" must be in [0, 1], got ",
                                              std::to_string(f)));
          }
          out[static_cast<std::size_t>(i)] = Rotation::Slerp(ra.items[0], rb.items[0], f);
        }
        return Write(out, std::vector<py::ssize_t>(t.shape(), t.shape() + t.ndim()), rep);
      },
      py::arg("a"), py::arg("b"), py::arg("t"), py::kw_only(), py::arg("kind") = "quaternion",
      py::arg("sequence") = py::none(), py::arg("degrees") = false);

  m.def(
      "angle",
      [](const DoubleArray& a, const DoubleArray& b, const std::string& kind, const std::optional<std::string>& sequence,
         bool degrees) {
        const Pair p = ReadPair(a, b, kind, sequence, degrees, "angle");
        DoubleArray out(p.shape);
        double* o = out.mutable_data();
        for (std::size_t i = 0; i < p.size(); ++i) o[i] = Broadcast(p.a.items, i).AngleTo(Broadcast(p.b.items, i));
        return py::array(std::move(out));
      },
      py::arg("a"), py::arg("b"), py::kw_only(), py::arg("kind") = "quaternion", py::arg("sequence") = py::none(),
      py::arg("degrees") = false);

  m.def(
      "mean",
      [](const DoubleArray& rotations, const std::optional<DoubleArray>& weights, const std::string& kind,
         const std::optional<std::string>& sequence, bool degrees) {
        const Representation rep = RepresentationArgument(kind, sequence, degrees);
        const Rotations r = Read(rotations, rep, "rotations");
        std::vector<double> w;
        if (weights) {
          if (weights->ndim() != 1) {
            RaiseInvalidArgument(core::StrCat("field \"weights\" must have shape (n,), got ", ShapeText(*weights)));
          }
          w.assign(weights->data(), weights->data() + weights->size());
        }
        const Rotation mean = Take(core::WeightedMean(r.items, w));
        return Write({mean}, {}, rep);
      },
      py::arg("rotations"), py::arg("weights") = py::none(), py::kw_only(), py::arg("kind") = "quaternion",
      py::arg("sequence") = py::none(), py::arg("degrees") = false);
}

}  // namespace framegraph::python
