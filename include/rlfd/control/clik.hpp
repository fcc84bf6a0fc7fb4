#pragma once
/// \file
/// Closed-loop inverse kinematics (CLIK) of the paper's Eqs. (15)–(17), the task part:
///
///     q̇_T = J† (K_e e + ẋ_n),   e = [x_n − x ; log(q_n ⊗ q*)],   J† = Jᵀ (J Jᵀ + λ² I)⁻¹
///
/// with the pose error taken the short way round (q and −q are one orientation), the damped
/// least-squares (DLS) pseudo-inverse whose damping λ rises smoothly as the smallest singular value
/// of J falls below a threshold, and the null-space projector I − J†J. The k-adapted command of
/// Eq. (15), q̇ = k q̇_T + (I − k J†J) q̇0, is evaluated with one 6×6 solve as
/// q̇ = q̇0 + k J† (v − J q̇0), v = K_e e + ẋ_n (the two forms are equal).
///
/// Everything here is noexcept and allocation-free (fixed sizes only).

#include "rlfd/core/detail/numeric.hpp"
#include "rlfd/core/quaternion.hpp"

#include <Eigen/Core>

#include <cmath>

namespace rlfd {

/// Settings of the task-space controller. Times in seconds, lengths in metres.
template <typename Scalar>
struct ClikParams {
  /// K_e for the three position rows [1/s] (K_e = diag(gain_position I₃, gain_orientation I₃), positive definite).
  Scalar gain_position = Scalar(10);
  /// K_e for the three orientation rows [1/s].
  Scalar gain_orientation = Scalar(10);
  /// Adds the feed-forward ẋ_n (GMR's ∂μ/∂t: linear velocity, and the angular velocity 2 q̇_n ⊗ q_n*).
  bool feed_forward = true;
  /// λ_max: the damping reached at a singularity (σ_min = 0), in the Jacobian's units (m, rad per rad).
  Scalar damping_max = Scalar(0.05);
  /// ε: below this smallest singular value the damping rises, λ² = (1 − (σ_min/ε)²) λ_max²
  /// (the rule of Nakamura and Hanafusa, as used by Chiaverini); above it J† is the exact pseudo-inverse.
  Scalar singular_threshold = Scalar(0.05);
  /// Beyond the paper: the feedback K_e e of the position rows is scaled down (its direction kept) so that its
  /// norm is at most this speed [m/s]. An arm pushed far off its path by an evasion then returns at a bounded
  /// speed rather than at K_e times the error. +inf: no bound (the paper's law).
  Scalar max_correction_speed = Eigen::NumTraits<Scalar>::infinity();
  /// The same for the orientation rows [rad/s].
  Scalar max_correction_rate = Eigen::NumTraits<Scalar>::infinity();
};

/// The 6-D pose error [position; orientation] from the current pose (p, q) to the desired one
/// (p_d, q_d), base frame: position difference p_d − p and the rotation vector log(q_d ⊗ q*) of the
/// rotation that takes q to q_d, the short way round (|angle| ≤ π whatever the signs of q and q_d).
/// Quaternions (w, x, y, z) need not be unit. NaN in, NaN out.
template <typename Scalar>
Eigen::Matrix<Scalar, 6, 1> pose_error(const Eigen::Matrix<Scalar, 3, 1>& p, const Eigen::Matrix<Scalar, 4, 1>& q,
                                       const Eigen::Matrix<Scalar, 3, 1>& p_d,
                                       const Eigen::Matrix<Scalar, 4, 1>& q_d) noexcept {
  Eigen::Matrix<Scalar, 6, 1> e;
  e.template head<3>() = p_d - p;
  e.template tail<3>() = quat_log(quat_multiply(q_d, quat_conjugate(q)));
  return e;
}

/// The angular velocity ω (base frame) of an orientation path q(t) with derivative q̇: vec(2 q̇ ⊗ q*) / ‖q‖²
/// (q need not be unit; the scalar part of 2 q̇ ⊗ q* is the rate of change of ‖q‖², not a rotation).
template <typename Scalar>
Eigen::Matrix<Scalar, 3, 1> angular_velocity_from_quaternion_rate(const Eigen::Matrix<Scalar, 4, 1>& q,
                                                                  const Eigen::Matrix<Scalar, 4, 1>& q_dot) noexcept {
  const Eigen::Matrix<Scalar, 4, 1> w = quat_multiply(q_dot, quat_conjugate(q));
  const Scalar n2 = q.squaredNorm();
  return (Scalar(2) / n2) * w.template tail<3>();
}

/// The damped least-squares solver of one control cycle for a 6×DoF Jacobian: factors J Jᵀ + λ² I
/// once, then applies J† = Jᵀ (J Jᵀ + λ² I)⁻¹ to any number of task vectors.
///
/// Damping rule: λ² = (1 − (σ_min/ε)²) λ_max² when σ_min < ε, else 0, where σ_min, the smallest
/// singular value of J, is estimated by inverse iteration on the Cholesky factor of J Jᵀ (one step
/// per factor(), warm-started from the previous call's singular vector: cheap, and it converges within
/// a few cycles, fastest exactly where it matters, near a singularity, where σ_min is well separated
/// from the others). A rank-deficient
/// J Jᵀ (its Cholesky factorisation fails) counts as σ_min = 0. The estimate is a Rayleigh quotient,
/// so never below the true σ_min: the damping is never larger than the rule's.
template <typename Scalar, int DoF>
class DlsSolver {
 public:
  using Jacobian = Eigen::Matrix<Scalar, 6, DoF>;
  using JointVector = Eigen::Matrix<Scalar, DoF, 1>;
  using Vector6 = Eigen::Matrix<Scalar, 6, 1>;
  using Matrix6 = Eigen::Matrix<Scalar, 6, 6>;

  DlsSolver() noexcept { reset(); }

  /// Forgets the warm start (the singular-vector estimate).
  void reset() noexcept {
    v_min_.setConstant(Scalar(1) / std::sqrt(Scalar(6)));
    sigma_min_ = Scalar(0);
    damping_ = Scalar(0);
  }

  /// Factors J Jᵀ + λ² I for this cycle's J, λ from the rule above. Returns false when J is not finite
  /// or the damped matrix cannot be factored (then solve() must not be used).
  bool factor(const Jacobian& J, const ClikParams<Scalar>& params) noexcept {
    using std::sqrt;
    j_ = J;
    if (!detail::all_finite_values(J)) return false;
    Matrix6 jjt = J * J.transpose();
    const Scalar eps2 = params.singular_threshold * params.singular_threshold;
    Scalar sigma2 = Scalar(0);
    l_ = jjt;
    if (cholesky6(l_, inv_diag_)) {
      // One step of inverse iteration on (J Jᵀ)⁻¹ = L⁻ᵀ L⁻¹ (its largest eigenvalue is 1/σ_min²) per cycle,
      // warm-started from the previous cycle's vector: J changes little from one cycle to the next.
      Vector6 x = v_min_;
      solve6(l_, inv_diag_, x);
      const Scalar n = x.norm();
      if (!(n > Scalar(0)) || !detail::is_finite_value(n)) {
        x.setConstant(Scalar(1) / sqrt(Scalar(6)));
      } else {
        x *= Scalar(1) / n;
      }
      v_min_ = x;
      sigma2 = x.dot(jjt * x);  // Rayleigh quotient: >= σ_min²
      if (!(sigma2 >= Scalar(0))) sigma2 = Scalar(0);
    }
    sigma_min_ = sqrt(sigma2);
    Scalar lambda2 = Scalar(0);
    if (sigma2 < eps2) lambda2 = (Scalar(1) - sigma2 / eps2) * params.damping_max * params.damping_max;
    damping_ = sqrt(lambda2);
    if (lambda2 > Scalar(0) || sigma2 <= Scalar(0)) {
      l_ = jjt;
      l_.diagonal().array() += lambda2;
      if (!cholesky6(l_, inv_diag_)) return false;
    }
    return true;
  }

  /// J† y = Jᵀ (J Jᵀ + λ² I)⁻¹ y, after factor().
  JointVector solve(const Vector6& y) const noexcept {
    Vector6 z = y;
    solve6(l_, inv_diag_, z);
    return j_.transpose() * z;
  }

  /// The k-adapted command of Eq. (15), q̇ = k J† v + (I − k J†J) q̇0, as q̇0 + k J† (v − J q̇0).
  JointVector command(const Vector6& v, const JointVector& qdot0, const Scalar& k) const noexcept {
    return qdot0 + k * solve(v - j_ * qdot0);
  }

  /// Eq. (15) with one k per task row, K = diag(k_1..k_6): q̇ = J† K v + (I − J† K J) q̇0 = q̇0 + J† K (v − J q̇0)
  /// (e.g. K = diag(k, k, k, 1, 1, 1) relaxes the position and keeps the orientation task).
  JointVector command(const Vector6& v, const JointVector& qdot0, const Vector6& k_rows) const noexcept {
    return qdot0 + solve(k_rows.cwiseProduct(v - j_ * qdot0));
  }

  /// The null-space projector I − J†J of the factored J (for analysis; the command never forms it).
  Eigen::Matrix<Scalar, DoF, DoF> null_space_projector() const noexcept {
    Eigen::Matrix<Scalar, 6, DoF> z = j_;
    for (int c = 0; c < DoF; ++c) {
      Vector6 col = z.col(c);
      solve6(l_, inv_diag_, col);
      z.col(c) = col;
    }
    Eigen::Matrix<Scalar, DoF, DoF> p = -(j_.transpose() * z);
    p.diagonal().array() += Scalar(1);
    return p;
  }

  /// The pseudo-inverse J† itself (DoF×6; for analysis).
  Eigen::Matrix<Scalar, DoF, 6> pseudo_inverse() const noexcept {
    Matrix6 inv = Matrix6::Identity();
    for (int c = 0; c < 6; ++c) {
      Vector6 col = inv.col(c);
      solve6(l_, inv_diag_, col);
      inv.col(c) = col;
    }
    return j_.transpose() * inv;
  }

  /// λ of the last factor().
  Scalar damping() const noexcept { return damping_; }
  /// The estimate of σ_min of the last factor() (0 when J Jᵀ was rank-deficient).
  Scalar sigma_min() const noexcept { return sigma_min_; }

 private:
  /// In-place lower Cholesky factor of a 6×6 SPD matrix (lower triangle read), with the reciprocals of its
  /// diagonal in inv_diag (the solves then multiply instead of dividing); false if not SPD.
  static bool cholesky6(Matrix6& a, Vector6& inv_diag) noexcept {
    using std::sqrt;
    for (int j = 0; j < 6; ++j) {
      Scalar d = a(j, j);
      for (int k = 0; k < j; ++k) d -= a(j, k) * a(j, k);
      if (!(d > Scalar(0)) || !detail::is_finite_value(d)) return false;
      const Scalar ljj = sqrt(d);
      a(j, j) = ljj;
      const Scalar inv = Scalar(1) / ljj;
      inv_diag(j) = inv;
      for (int i = j + 1; i < 6; ++i) {
        Scalar s = a(i, j);
        for (int k = 0; k < j; ++k) s -= a(i, k) * a(j, k);
        a(i, j) = s * inv;
      }
    }
    return true;
  }
  /// x ← (L Lᵀ)⁻¹ x.
  static void solve6(const Matrix6& l, const Vector6& inv_diag, Vector6& x) noexcept {
    for (int i = 0; i < 6; ++i) {
      Scalar s = x(i);
      for (int k = 0; k < i; ++k) s -= l(i, k) * x(k);
      x(i) = s * inv_diag(i);
    }
    for (int i = 5; i >= 0; --i) {
      Scalar s = x(i);
      for (int k = i + 1; k < 6; ++k) s -= l(k, i) * x(k);
      x(i) = s * inv_diag(i);
    }
  }

  Jacobian j_ = Jacobian::Zero();
  Matrix6 l_ = Matrix6::Identity();
  Vector6 inv_diag_ = Vector6::Ones();
  Vector6 v_min_;
  Scalar sigma_min_ = Scalar(0);
  Scalar damping_ = Scalar(0);
};

namespace detail {
/// x scaled by one factor so that ‖x‖ ≤ bound (unchanged when it is already, or when the bound is +inf).
template <typename Scalar>
Eigen::Matrix<Scalar, 3, 1> norm_bounded(const Eigen::Matrix<Scalar, 3, 1>& x, const Scalar& bound) noexcept {
  const Scalar n2 = x.squaredNorm();
  if (!(n2 > bound * bound)) return x;  // also bound = +inf
  using std::sqrt;
  return (bound / sqrt(n2)) * x;
}
}  // namespace detail

/// The task-space velocity of the CLIK law, v = K_e e + ẋ_n (6-vector [linear; angular]); with
/// DlsSolver::solve it gives q̇_T = J† v. The feedback K_e e of the position and of the orientation rows is
/// bounded in norm by max_correction_speed and max_correction_rate (beyond the paper; +inf by default).
template <typename Scalar>
Eigen::Matrix<Scalar, 6, 1> task_velocity(const Eigen::Matrix<Scalar, 6, 1>& pose_err,
                                          const Eigen::Matrix<Scalar, 6, 1>& feed_forward,
                                          const ClikParams<Scalar>& params) noexcept {
  Eigen::Matrix<Scalar, 6, 1> v;
  v.template head<3>() =
      detail::norm_bounded<Scalar>(params.gain_position * pose_err.template head<3>(), params.max_correction_speed);
  v.template tail<3>() =
      detail::norm_bounded<Scalar>(params.gain_orientation * pose_err.template tail<3>(), params.max_correction_rate);
  if (params.feed_forward) v += feed_forward;
  return v;
}

}  // namespace rlfd
