#pragma once

// Small POD pose math for the lookup hot path: Hamilton quaternions (w, x, y, z) and 3-vectors
// as plain doubles, composed without matrices and without re-normalising.

#include <cmath>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "hot_path.h"

namespace framegraph::core::internal {

/// X_AB as a unit quaternion q_AB (w, x, y, z) and a translation p_AoBo_A.
struct Pose {
  double q[4] = {1, 0, 0, 0};
  double p[3] = {0, 0, 0};
};

/// v_A = q_AB * v_B.
FRAMEGRAPH_HOT_INLINE void Rotate(const double* q, const double* v, double* out) {
  // t = 2 (q_v × v); out = v + w t + q_v × t.
  const double tx = 2 * (q[2] * v[2] - q[3] * v[1]);
  const double ty = 2 * (q[3] * v[0] - q[1] * v[2]);
  const double tz = 2 * (q[1] * v[1] - q[2] * v[0]);
  out[0] = v[0] + q[0] * tx + (q[2] * tz - q[3] * ty);
  out[1] = v[1] + q[0] * ty + (q[3] * tx - q[1] * tz);
  out[2] = v[2] + q[0] * tz + (q[1] * ty - q[2] * tx);
}

/// out = a * b (Hamilton), each component summed left to right as written here.
FRAMEGRAPH_HOT_INLINE void QuatMulScalar(const double* a, const double* b, double* out) {
  const double w = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
  const double x = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
  const double y = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
  const double z = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
  out[0] = w;
  out[1] = x;
  out[2] = y;
  out[3] = z;
}

/// QuatMulScalar with two components per SSE2 instruction, bit for bit: the same products, summed
/// in the same order, where x - a·b is computed as x + a·(-b) (IEEE subtraction is addition of the
/// negation, and a·(-b) = -(a·b) exactly). A walk composes once per link, and the baseline x86-64
/// target has no 3-operand or fused forms: this is 14 fewer instructions per product.
FRAMEGRAPH_HOT_INLINE void QuatMul(const double* a, const double* b, double* out) {
#if defined(__SSE2__)
  const __m128d b01 = _mm_loadu_pd(b);
  const __m128d b23 = _mm_loadu_pd(b + 2);
  const __m128d b10 = _mm_shuffle_pd(b01, b01, 1);
  const __m128d b32 = _mm_shuffle_pd(b23, b23, 1);
  const __m128d neg_lo = _mm_set_pd(0.0, -0.0);  // flips the sign of lane 0 (w, y)
  const __m128d neg_hi = _mm_set_pd(-0.0, 0.0);  // of lane 1 (x, z)
  const __m128d neg_both = _mm_set1_pd(-0.0);
  const __m128d a0 = _mm_set1_pd(a[0]);
  const __m128d a1 = _mm_set1_pd(a[1]);
  const __m128d a2 = _mm_set1_pd(a[2]);
  const __m128d a3 = _mm_set1_pd(a[3]);
  // (w, x) = a0 (b0, b1) + a1 (-b1, b0) + a2 (-b2, b3) + a3 (-b3, -b2)
  __m128d wx = _mm_mul_pd(a0, b01);
  wx = _mm_add_pd(wx, _mm_mul_pd(a1, _mm_xor_pd(b10, neg_lo)));
  wx = _mm_add_pd(wx, _mm_mul_pd(a2, _mm_xor_pd(b23, neg_lo)));
  wx = _mm_add_pd(wx, _mm_mul_pd(a3, _mm_xor_pd(b32, neg_both)));
  // (y, z) = a0 (b2, b3) + a1 (-b3, b2) + a2 (b0, -b1) + a3 (b1, b0)
  __m128d yz = _mm_mul_pd(a0, b23);
  yz = _mm_add_pd(yz, _mm_mul_pd(a1, _mm_xor_pd(b32, neg_lo)));
  yz = _mm_add_pd(yz, _mm_mul_pd(a2, _mm_xor_pd(b01, neg_hi)));
  yz = _mm_add_pd(yz, _mm_mul_pd(a3, b10));
  _mm_storeu_pd(out, wx);
  _mm_storeu_pd(out + 2, yz);
#else
  QuatMulScalar(a, b, out);
#endif
}

/// X_AC = X_AB * X_BC.
FRAMEGRAPH_HOT_INLINE Pose Compose(const Pose& X_AB, const Pose& X_BC) {
  Pose X_AC;
  QuatMul(X_AB.q, X_BC.q, X_AC.q);
  double r[3];
  Rotate(X_AB.q, X_BC.p, r);
  X_AC.p[0] = X_AB.p[0] + r[0];
  X_AC.p[1] = X_AB.p[1] + r[1];
  X_AC.p[2] = X_AB.p[2] + r[2];
  return X_AC;
}

FRAMEGRAPH_HOT_INLINE Pose Inverse(const Pose& X_AB) {
  Pose X_BA;
  X_BA.q[0] = X_AB.q[0];
  X_BA.q[1] = -X_AB.q[1];
  X_BA.q[2] = -X_AB.q[2];
  X_BA.q[3] = -X_AB.q[3];
  double r[3];
  Rotate(X_BA.q, X_AB.p, r);
  X_BA.p[0] = -r[0];
  X_BA.p[1] = -r[1];
  X_BA.p[2] = -r[2];
  return X_BA;
}

/// sin and cos of x in [0, π/2] by Taylor polynomials, absolute error below 5e-14 on the whole
/// range and below 1e-17 for x <= 0.25 (the usual case: consecutive samples are close), several
/// times cheaper than libm's sin + cos. The degree drops for small x.
FRAMEGRAPH_HOT_INLINE void SinCosHalfPi(double x, double* s, double* c) {
  const double x2 = x * x;
  double ps;
  double pc;
  if (x <= 0.25) {
    // Next terms: x^13/13! < 2.5e-18, x^14/14! < 5e-20.
    ps = -1.0 / 39916800.0;
    pc = 1.0 / 479001600.0;
  } else {
    // Next terms: x^19/19! < 4.4e-14, x^20/20! < 3.5e-15.
    ps = 1.0 / 355687428096000.0;                 // 1/17!
    ps = -1.0 / 1307674368000.0 + x2 * ps;
    ps = 1.0 / 6227020800.0 + x2 * ps;
    ps = -1.0 / 39916800.0 + x2 * ps;
    pc = 1.0 / 6402373705728000.0;                // 1/18!
    pc = 1.0 / 20922789888000.0 - x2 * pc;
    pc = 1.0 / 87178291200.0 - x2 * pc;
    pc = 1.0 / 479001600.0 - x2 * pc;
  }
  ps = 1.0 / 362880.0 + x2 * ps;
  ps = -1.0 / 5040.0 + x2 * ps;
  ps = 1.0 / 120.0 + x2 * ps;
  ps = -1.0 / 6.0 + x2 * ps;
  *s = x + x * x2 * ps;
  pc = 1.0 / 3628800.0 - x2 * pc;
  pc = 1.0 / 40320.0 - x2 * pc;
  pc = 1.0 / 720.0 - x2 * pc;
  pc = 1.0 / 24.0 - x2 * pc;
  pc = 0.5 - x2 * pc;
  *c = 1.0 - x2 * pc;
}

/// Per-segment slerp data for the segment a -> b. Stored packed (one double) with the samples.
struct SlerpSegment {
  double theta = 0;    ///< half the rotation angle between a and b (short path), in [0, π/2]
  double cos_theta = 1;
  double inv_sin = 0;  ///< 1 / sin(theta); 0 selects linear blending (theta ~ 0)
  double sign = 1;     ///< -1 when b's quaternion must be negated for the short path

  /// theta with the sign's sign bit (-0.0 keeps it at theta = 0).
  double Packed() const { return std::copysign(theta, sign); }
  static inline SlerpSegment Unpack(double packed);
};

FRAMEGRAPH_HOT_INLINE SlerpSegment SlerpSegment::Unpack(double packed) {
  SlerpSegment s;
  s.sign = std::signbit(packed) ? -1.0 : 1.0;
  s.theta = std::fabs(packed);
  double sin_theta;
  SinCosHalfPi(s.theta, &sin_theta, &s.cos_theta);
  s.inv_sin = s.theta > 1e-12 ? 1.0 / sin_theta : 0.0;
  return s;
}

inline SlerpSegment MakeSlerpSegment(const double* qa, const double* qb) {
  SlerpSegment s;
  const double dot = qa[0] * qb[0] + qa[1] * qb[1] + qa[2] * qb[2] + qa[3] * qb[3];
  s.sign = dot < 0 ? -1.0 : 1.0;
  double diff2 = 0;
  double sum2 = 0;
  for (int i = 0; i < 4; ++i) {
    const double d = qa[i] - s.sign * qb[i];
    const double m = qa[i] + s.sign * qb[i];
    diff2 += d * d;
    sum2 += m * m;
  }
  // The angle between two unit vectors, accurate at both ends.
  s.theta = 2.0 * std::atan2(std::sqrt(diff2), std::sqrt(sum2));
  s.cos_theta = std::cos(s.theta);
  s.inv_sin = s.theta > 1e-12 ? 1.0 / std::sin(s.theta) : 0.0;
  return s;
}

/// q = slerp(qa, qb, f) along the short path, using the precomputed segment data.
FRAMEGRAPH_HOT_INLINE void SlerpWith(const SlerpSegment& seg, const double* qa, const double* qb, double f, double* out) {
  double ka;
  double kb;
  if (seg.inv_sin == 0) {
    ka = 1 - f;
    kb = f;
  } else {
    double s;
    double c;
    SinCosHalfPi(f * seg.theta, &s, &c);
    // sin((1-f)θ)/sinθ = cos(fθ) - cosθ·sin(fθ)/sinθ
    kb = s * seg.inv_sin;
    ka = c - seg.cos_theta * kb;
  }
  kb *= seg.sign;
  for (int i = 0; i < 4; ++i) out[i] = ka * qa[i] + kb * qb[i];
}

}  // namespace framegraph::core::internal
