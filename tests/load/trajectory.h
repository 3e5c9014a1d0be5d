#pragma once

// The load generator's known, analytic frame motion, so every lookup reply can be checked.
//
// Frames: W "world" (the root), F_i "f<i>", i in [0, frames). The frames form frames/depth chains
// of `depth` links hanging from W: F_i's parent is W when i % depth == 0, else F_(i-1). Any lookup
// between two frames therefore walks at most 2·depth edges, whatever the number of frames, which
// is what lets a run show that lookup cost does not grow with the graph.
//
// Link motion (τ = seconds since t0): X_PC(τ) has rotation exp(ω_i τ · a_i) about a fixed unit
// axis a_i and translation (c_i + v_i τ, d_i, e_i). Both are exactly reproduced by tf2-style
// interpolation between any two samples (slerp of a constant-rate rotation about a fixed axis and
// lerp of a linear translation are exact), so the expected answer at *any* time inside the
// published window is the analytic X(τ), to rounding.

#include <cmath>
#include <cstdint>
#include <string>

#include <Eigen/Geometry>

#include "framegraph/core/rigid_transform.h"
#include "framegraph/core/rotation.h"
#include "framegraph/core/str_cat.h"

namespace framegraph::load {

inline constexpr const char* kRoot = "world";

class Trajectory {
 public:
  Trajectory(int frames, int depth, std::int64_t t0_ns) : frames_(frames), depth_(depth < 1 ? 1 : depth), t0_ns_(t0_ns) {}

  int frames() const { return frames_; }
  int depth() const { return depth_; }
  std::int64_t t0_ns() const { return t0_ns_; }

  static std::string Name(int i) { return i < 0 ? std::string(kRoot) : core::StrCat("f", std::to_string(i)); }
  /// Index of F_i's parent, -1 for W.
  int Parent(int i) const { return i % depth_ == 0 ? -1 : i - 1; }

  /// X_PC of link i (P = parent of F_i, C = F_i) at absolute time t_ns.
  core::RigidTransform Link(int i, std::int64_t t_ns) const {
    const double tau = static_cast<double>(t_ns - t0_ns_) * 1e-9;
    const double w = 0.2 + 0.05 * (i % 7);  // rad/s
    const Eigen::Vector3d axis = Eigen::Vector3d(1.0, 0.5 * (i % 3), 2.0 - 0.25 * (i % 5)).normalized();
    const Eigen::Quaterniond q(Eigen::AngleAxisd(w * tau, axis));
    const Eigen::Vector3d p(0.5 + 0.01 * (i % 11) + 0.1 * tau, 0.02 * (i % 13) - 0.1, 0.3);
    return core::RigidTransform(core::Rotation::MakeUnchecked(q), p);
  }

  /// X_WF: frame F_i's pose in the root at t_ns.
  core::RigidTransform World(int i, std::int64_t t_ns) const {
    if (i < 0) return core::RigidTransform();
    core::RigidTransform X = Link(i, t_ns);
    for (int k = Parent(i); k >= 0; k = Parent(k)) X = Link(k, t_ns) * X;
    return X;
  }

  /// X_TS (target T, source S; -1 is W) at t_ns.
  core::RigidTransform Expected(int target, int source, std::int64_t t_ns) const {
    return World(target, t_ns).inverse() * World(source, t_ns);
  }

  /// Largest deviation between two transforms: translation (m) and rotation angle (rad), summed.
  static double Distance(const core::RigidTransform& a, const core::RigidTransform& b) {
    const double dp = (a.translation() - b.translation()).norm();
    const double dq = a.rotation().quaternion().angularDistance(b.rotation().quaternion());
    return dp + dq;
  }

 private:
  int frames_;
  int depth_;
  std::int64_t t0_ns_;
};

}  // namespace framegraph::load
