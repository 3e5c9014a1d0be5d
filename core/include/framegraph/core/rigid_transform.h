#pragma once

#include <Eigen/Core>

#include "framegraph/core/result.h"
#include "framegraph/core/rotation.h"

namespace framegraph::core {

/// X_AB: the pose of frame B in frame A, i.e. the rigid transform that maps a point measured in
/// B to A: p_AQ = X_AB * p_BQ = R_AB · p_BQ + p_AoBo_A.
/// Inner letters cancel: X_AC = X_AB * X_BC, X_BA = X_AB.inverse().
/// Value type: copyable, movable. Thread-compatible.
class RigidTransform {
 public:
  /// The identity.
  RigidTransform() = default;
  RigidTransform(const Rotation& R_AB, const Eigen::Vector3d& p_AoBo_A) : R_AB_(R_AB), p_AoBo_A_(p_AoBo_A) {}

  /// From a homogeneous 4×4 [[R, p], [0 0 0 1]]. Validates R as Rotation::FromMatrix does, that
  /// every entry is finite, and that the bottom row is (0, 0, 0, 1) to 1e-9.
  static Result<RigidTransform> FromMatrix4(const Eigen::Matrix4d& X_AB);
  /// Validates that translation is finite; the rotation is already valid by construction.
  static Result<RigidTransform> Make(const Rotation& R_AB, const Eigen::Vector3d& p_AoBo_A);

  const Rotation& rotation() const { return R_AB_; }
  const Eigen::Vector3d& translation() const { return p_AoBo_A_; }
  Eigen::Matrix4d ToMatrix4() const;

  /// X_AC = X_AB * X_BC.
  RigidTransform operator*(const RigidTransform& X_BC) const {
    return RigidTransform(R_AB_ * X_BC.R_AB_, p_AoBo_A_ + R_AB_ * X_BC.p_AoBo_A_);
  }
  /// p_AQ = X_AB * p_BQ (a point: rotated and translated).
  Eigen::Vector3d operator*(const Eigen::Vector3d& p_BQ) const { return R_AB_ * p_BQ + p_AoBo_A_; }
  /// v_A = R_AB · v_B (a free vector: rotated only).
  Eigen::Vector3d ApplyToVector(const Eigen::Vector3d& v_B) const { return R_AB_ * v_B; }
  /// X_BA.
  RigidTransform inverse() const;

  /// Translation lerp and rotation slerp (short path), fraction in [0, 1] (0 gives `a`).
  static RigidTransform Interpolate(const RigidTransform& a, const RigidTransform& b, double fraction);

 private:
  Rotation R_AB_;
  Eigen::Vector3d p_AoBo_A_ = Eigen::Vector3d::Zero();
};

}  // namespace framegraph::core
