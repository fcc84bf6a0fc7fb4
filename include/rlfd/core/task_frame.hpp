#pragma once
/// \file
/// A task frame {A, b} of a task-parameterised model: a point x_local expressed in the frame is
/// x_world = A x_local + b, and a frame-local Gaussian maps to N(A μ + b, A Σ Aᵀ) in the world.
///
/// The paper's 8-D layout is [t, x, y, z, qw, qx, qy, qz]: for a frame at position p with orientation
/// q_f (w, x, y, z), A = blockdiag(1, R(q_f), L(q_f)) and b = [0, p, 0], where R is the rotation
/// matrix and L the quaternion left-multiplication matrix, so a local orientation q_local becomes
/// q_world = q_f ⊗ q_local = L(q_f) q_local (see quaternion.hpp). Other layouts (pbdlib's 2-D and 3-D
/// data) give A and b directly.

#include <Eigen/Core>
#include <Eigen/LU>

#include <cmath>

#include "rlfd/core/assert.hpp"
#include "rlfd/core/detail/numeric.hpp"
#include "rlfd/core/gaussian.hpp"
#include "rlfd/core/quaternion.hpp"

namespace rlfd {

/// A task frame {A, b} of dimension Dim (or Eigen::Dynamic): x_world = A x_local + b.
template <typename Scalar, int Dim = Eigen::Dynamic>
struct TaskFrame {
  using Vector = Eigen::Matrix<Scalar, Dim, 1>;
  using Matrix = Eigen::Matrix<Scalar, Dim, Dim>;
  using GaussianType = Gaussian<Scalar, Dim>;
  static constexpr int kDim = Dim;

  Matrix A;  ///< linear part (Dim×Dim, invertible)
  Vector b;  ///< offset (Dim)

  /// The identity frame for a fixed Dim; an empty (0-dimensional) frame for Dynamic.
  TaskFrame() : TaskFrame(identity(Dim == Eigen::Dynamic ? Eigen::Index(0) : Eigen::Index(Dim))) {}

  /// The frame {A, b}. Throws std::invalid_argument if A is not square, the sizes disagree, an entry
  /// is not finite, or A is singular.
  TaskFrame(const Matrix& A_in, const Vector& b_in) : A(A_in), b(b_in) { validate("TaskFrame"); }

  /// The identity frame {I, 0} of dimension `dim`.
  static TaskFrame identity(Eigen::Index dim) {
    check_argument(dim >= 0 && (Dim == Eigen::Dynamic || dim == Dim), "TaskFrame::identity: dimension ", dim,
                   " does not match the compile-time dimension ", Dim);
    TaskFrame f(NoCheck{});
    f.A.setIdentity(dim, dim);
    f.b.setZero(dim);
    return f;
  }

  /// Frame of a pose for the paper's 8-D layout [t, x, y, z, qw, qx, qy, qz]:
  /// A = blockdiag(1, R(q), L(q)), b = [0, p, 0]. The quaternion (w, x, y, z) is normalised; a zero or
  /// non-finite quaternion or a non-finite position throws std::invalid_argument.
  template <typename DerivedP, typename DerivedQ>
  static TaskFrame from_pose(const Eigen::MatrixBase<DerivedP>& position,
                             const Eigen::MatrixBase<DerivedQ>& quaternion) {
    static_assert(Dim == 8 || Dim == Eigen::Dynamic, "TaskFrame::from_pose: the pose layout is 8-D");
    return from_pose_at(8, 1, 4, position, quaternion);
  }

  /// Frame of a pose for any layout: the position occupies rows [position_row, position_row + 3) and
  /// the quaternion rows [quaternion_row, quaternion_row + 4) of a `dim`-dimensional vector; every other
  /// coordinate (e.g. time) passes through unchanged. Pass −1 to leave out either block.
  template <typename DerivedP, typename DerivedQ>
  static TaskFrame from_pose_at(Eigen::Index dim, Eigen::Index position_row, Eigen::Index quaternion_row,
                                const Eigen::MatrixBase<DerivedP>& position,
                                const Eigen::MatrixBase<DerivedQ>& quaternion) {
    const Eigen::Matrix<Scalar, 3, 1> p = detail::to_vector3(position);
    check_argument(detail::all_finite_values(p), "TaskFrame::from_pose: position contains NaN or inf");
    const Quaternion<Scalar> q = quat_normalized(quaternion);
    check_argument(position_row < 0 || position_row + 3 <= dim, "TaskFrame::from_pose: position rows [", position_row,
                   ", ", position_row + 3, ") do not fit in dimension ", dim);
    check_argument(quaternion_row < 0 || quaternion_row + 4 <= dim, "TaskFrame::from_pose: quaternion rows [",
                   quaternion_row, ", ", quaternion_row + 4, ") do not fit in dimension ", dim);
    check_argument(position_row < 0 || quaternion_row < 0 || position_row + 3 <= quaternion_row ||
                       quaternion_row + 4 <= position_row,
                   "TaskFrame::from_pose: position and quaternion rows overlap");
    TaskFrame f = identity(dim);
    // Element loops rather than block assignments: GCC 12 -O3 reports a false -Warray-bounds on packet
    // loads from a 3-vector copied into a dynamic block.
    if (position_row >= 0) {
      const Eigen::Matrix<Scalar, 3, 3> r = quat_to_rotation(q);
      for (Eigen::Index i = 0; i < 3; ++i) {
        f.b(position_row + i) = p(i);
        for (Eigen::Index j = 0; j < 3; ++j) f.A(position_row + i, position_row + j) = r(i, j);
      }
    }
    if (quaternion_row >= 0) {
      const Eigen::Matrix<Scalar, 4, 4> l = quat_left_matrix(q);
      for (Eigen::Index i = 0; i < 4; ++i)
        for (Eigen::Index j = 0; j < 4; ++j) f.A(quaternion_row + i, quaternion_row + j) = l(i, j);
    }
    return f;
  }

  /// Dimension of the frame.
  Eigen::Index dim() const noexcept { return b.size(); }

  /// Throws std::invalid_argument, prefixed by `what`, if the frame is malformed (see the constructor).
  void validate(const std::string& what) const {
    check_argument(A.rows() == A.cols(), what, ": A is ", A.rows(), "x", A.cols(), ", not square");
    check_argument(A.rows() == b.size(), what, ": A is ", A.rows(), "x", A.cols(), " but b has ", b.size(), " entries");
    check_argument(detail::all_finite_values(A) && detail::all_finite_values(b), what, ": A or b contains NaN or inf");
    if (b.size() > 0) {
      const Eigen::FullPivLU<Matrix> lu(A);
      check_argument(lu.isInvertible(), what, ": A is singular (rank ", lu.rank(), " of ", A.rows(), ")");
    }
  }

  /// World coordinates A x + b of frame-local points (a vector or a D×N matrix of columns).
  template <typename Derived>
  Eigen::Matrix<Scalar, Dim, Derived::ColsAtCompileTime> to_world(const Eigen::MatrixBase<Derived>& x_local) const {
    Eigen::Matrix<Scalar, Dim, Derived::ColsAtCompileTime> x = A * x_local;
    x.colwise() += b;
    return x;
  }

  /// Frame-local coordinates A⁻¹ (x − b) of world points (a vector or a D×N matrix of columns), by an
  /// LU solve (never an explicit inverse). Allocation-free for a fixed Dim and a vector x.
  template <typename Derived>
  Eigen::Matrix<Scalar, Dim, Derived::ColsAtCompileTime> to_local(const Eigen::MatrixBase<Derived>& x_world) const {
    Eigen::Matrix<Scalar, Dim, Derived::ColsAtCompileTime> centred = x_world;
    centred.colwise() -= b;
    const Eigen::PartialPivLU<Matrix> lu(A);
    return lu.solve(centred);
  }

  /// A frame-local Gaussian expressed in the world: N(A μ + b, A Σ Aᵀ).
  /// Throws std::invalid_argument if the dimensions differ.
  GaussianType to_world(const GaussianType& local) const {
    check_argument(local.dim() == dim(), "TaskFrame::to_world: Gaussian has dimension ", local.dim(), ", frame has ",
                   dim());
    return local.transformed(A, b);
  }

  /// A world Gaussian expressed in the frame: N(A⁻¹(μ − b), A⁻¹ Σ A⁻ᵀ).
  GaussianType to_local(const GaussianType& world) const {
    check_argument(world.dim() == dim(), "TaskFrame::to_local: Gaussian has dimension ", world.dim(), ", frame has ",
                   dim());
    const TaskFrame inv = inverse();
    return world.transformed(inv.A, inv.b);
  }

  /// The inverse frame {A⁻¹, −A⁻¹ b}: inverse().to_world(x) = to_local(x).
  TaskFrame inverse() const {
    TaskFrame f(NoCheck{});
    const Eigen::PartialPivLU<Matrix> lu(A);
    f.A = lu.inverse();
    f.b = -(f.A * b);
    return f;
  }

 private:
  struct NoCheck {};
  explicit TaskFrame(NoCheck) {}
};

}  // namespace rlfd
