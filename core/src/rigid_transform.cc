#include "framegraph/core/rigid_transform.h"

#include <cmath>
#include <string>

#include "framegraph/core/format.h"

namespace framegraph::core {
namespace {

constexpr double kBottomRowTolerance = 1e-9;

}  // namespace

Result<RigidTransform> RigidTransform::FromMatrix4(const Eigen::Matrix4d& X_AB) {
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) {
      if (!std::isfinite(X_AB(r, c))) {
        return InvalidArgument("non-finite value in homogeneous 4x4 transform: X(" + std::to_string(r) + ", " +
                               std::to_string(c) + ") = " + FormatNumber(X_AB(r, c)));
      }
    }
  }
  const Eigen::RowVector4d bottom = X_AB.row(3);
  const double bottom_error = (bottom - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff();
  if (bottom_error > kBottomRowTolerance) {
    return InvalidArgument("bottom row of homogeneous transform is (" + FormatNumber(bottom[0]) + ", " +
                           FormatNumber(bottom[1]) + ", " + FormatNumber(bottom[2]) + ", " + FormatNumber(bottom[3]) +
                           "), off (0, 0, 0, 1) by " + FormatNumber(bottom_error) + " > " +
                           FormatNumber(kBottomRowTolerance));
  }
  Result<Rotation> R_AB = Rotation::FromMatrix(X_AB.topLeftCorner<3, 3>());
  if (!R_AB) {
    return InvalidArgument("rotation block of homogeneous transform: " + R_AB.error().message);
  }
  return RigidTransform(*R_AB, X_AB.topRightCorner<3, 1>());
}

Result<RigidTransform> RigidTransform::Make(const Rotation& R_AB, const Eigen::Vector3d& p_AoBo_A) {
  if (!p_AoBo_A.allFinite()) {
    return InvalidArgument("non-finite value in translation (" + FormatNumber(p_AoBo_A.x()) + ", " +
                           FormatNumber(p_AoBo_A.y()) + ", " + FormatNumber(p_AoBo_A.z()) + ")");
  }
  return RigidTransform(R_AB, p_AoBo_A);
}

Eigen::Matrix4d RigidTransform::ToMatrix4() const {
  Eigen::Matrix4d X = Eigen::Matrix4d::Identity();
  X.topLeftCorner<3, 3>() = R_AB_.ToMatrix();
  X.topRightCorner<3, 1>() = p_AoBo_A_;
  return X;
}

RigidTransform RigidTransform::inverse() const {
  // X_BA = [R_ABᵀ, −R_ABᵀ·p_AoBo_A]: p_BoAo_B = −R_BA·p_AoBo_A.
  const Rotation R_BA = R_AB_.inverse();
  return RigidTransform(R_BA, -(R_BA * p_AoBo_A_));
}

RigidTransform RigidTransform::Interpolate(const RigidTransform& a, const RigidTransform& b, double fraction) {
  return RigidTransform(Rotation::Slerp(a.R_AB_, b.R_AB_, fraction),
                        a.p_AoBo_A_ + fraction * (b.p_AoBo_A_ - a.p_AoBo_A_));
}

}  // namespace framegraph::core
