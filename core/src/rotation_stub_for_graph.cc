// TEMPORARY stub for branch `graph`: the real rotation.cc / rigid_transform.cc come from branch
// `rotation`. The integrator drops this file when merging. Implements only what the frame graph,
// its tests and its benchmark call, simply and to the declared semantics.
#include <cmath>

#include "framegraph/core/rigid_transform.h"
#include "framegraph/core/rotation.h"

namespace framegraph::core {

namespace {
Eigen::Quaterniond Canonical(Eigen::Quaterniond q) {
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  return q;
}
}  // namespace

Result<Rotation> Rotation::FromQuaternion(double w, double x, double y, double z) {
  if (!std::isfinite(w) || !std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) {
    return InvalidArgument("quaternion has a non-finite component");
  }
  const double n = std::sqrt(w * w + x * x + y * y + z * z);
  if (n < 1e-12) return InvalidArgument("quaternion norm is below 1e-12");
  return Rotation(Canonical(Eigen::Quaterniond(w / n, x / n, y / n, z / n)));
}

Result<Rotation> Rotation::FromRollPitchYaw(double roll_rad, double pitch_rad, double yaw_rad) {
  if (!std::isfinite(roll_rad) || !std::isfinite(pitch_rad) || !std::isfinite(yaw_rad)) {
    return InvalidArgument("roll-pitch-yaw has a non-finite angle");
  }
  const Eigen::Quaterniond q = Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(pitch_rad, Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(roll_rad, Eigen::Vector3d::UnitX());
  return Rotation(Canonical(q.normalized()));
}

Rotation Rotation::MakeUnchecked(const Eigen::Quaterniond& q_AB) { return Rotation(Canonical(q_AB)); }

Eigen::Matrix3d Rotation::ToMatrix() const { return q_AB_.toRotationMatrix(); }

Rotation Rotation::operator*(const Rotation& R_BC) const { return Rotation(Canonical(q_AB_ * R_BC.q_AB_)); }

Rotation Rotation::inverse() const { return Rotation(Canonical(q_AB_.conjugate())); }

double Rotation::AngleTo(const Rotation& other) const {
  const Eigen::Quaterniond d = q_AB_.conjugate() * other.q_AB_;
  return 2.0 * std::atan2(d.vec().norm(), std::abs(d.w()));
}

Rotation Rotation::Slerp(const Rotation& a, const Rotation& b, double fraction) {
  Eigen::Quaterniond qb = b.q_AB_;
  double dot = a.q_AB_.dot(qb);
  if (dot < 0) {
    qb.coeffs() = -qb.coeffs();
    dot = -dot;
  }
  if (dot > 1.0 - 1e-12) {
    Eigen::Quaterniond q(a.q_AB_.coeffs() * (1 - fraction) + qb.coeffs() * fraction);
    return Rotation(Canonical(q.normalized()));
  }
  const double theta = std::acos(dot);
  const double s = std::sin(theta);
  const double ka = std::sin((1 - fraction) * theta) / s;
  const double kb = std::sin(fraction * theta) / s;
  Eigen::Quaterniond q(a.q_AB_.coeffs() * ka + qb.coeffs() * kb);
  return Rotation(Canonical(q.normalized()));
}

Result<RigidTransform> RigidTransform::Make(const Rotation& R_AB, const Eigen::Vector3d& p_AoBo_A) {
  if (!p_AoBo_A.allFinite()) return InvalidArgument("translation has a non-finite component");
  return RigidTransform(R_AB, p_AoBo_A);
}

RigidTransform RigidTransform::inverse() const {
  const Rotation R_BA = R_AB_.inverse();
  return RigidTransform(R_BA, -(R_BA * p_AoBo_A_));
}

RigidTransform RigidTransform::Interpolate(const RigidTransform& a, const RigidTransform& b, double fraction) {
  return RigidTransform(Rotation::Slerp(a.R_AB_, b.R_AB_, fraction),
                        a.p_AoBo_A_ + (b.p_AoBo_A_ - a.p_AoBo_A_) * fraction);
}

}  // namespace framegraph::core
