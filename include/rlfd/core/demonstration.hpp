#pragma once
/// \file
/// A demonstration: D×N samples (one column per time step) and the P task frames it was recorded in,
/// either constant over the demonstration or one per time step. Validated at construction against a
/// SampleLayout; every problem is reported as std::invalid_argument naming the demonstration, the
/// problem and the sample index.

#include <Eigen/Core>

#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "rlfd/core/assert.hpp"
#include "rlfd/core/detail/numeric.hpp"
#include "rlfd/core/quaternion.hpp"
#include "rlfd/core/task_frame.hpp"

namespace rlfd {

/// Which rows of a sample have a special meaning, and how strictly they are checked.
struct SampleLayout {
  /// Row of the time coordinate (strictly increasing over the samples), or −1 for none.
  Eigen::Index time_row = -1;
  /// First of the four rows (w, x, y, z) of a unit quaternion, or −1 for none.
  Eigen::Index quaternion_row = -1;
  /// Largest accepted | ‖q‖ − 1 | of a sample's quaternion.
  double quaternion_tolerance = 1e-3;
  /// Re-normalise the quaternions (within the tolerance) to unit norm.
  bool normalize_quaternions = true;
  /// Make the quaternion sequence hemisphere-continuous (see make_hemisphere_continuous).
  bool make_continuous = true;
  /// Required dimension D, or −1 for any.
  Eigen::Index expected_dim = -1;

  /// No special rows.
  static SampleLayout plain() { return SampleLayout{}; }
  /// Time in row 0, the rest free (pbdlib's [t, x1, x2] data, LASA).
  static SampleLayout time_first() {
    SampleLayout l;
    l.time_row = 0;
    return l;
  }
  /// The paper's 8-D layout [t, x, y, z, qw, qx, qy, qz].
  static SampleLayout pose8() {
    SampleLayout l;
    l.time_row = 0;
    l.quaternion_row = 4;
    l.expected_dim = 8;
    return l;
  }
};

/// A validated demonstration of dimension Dim (or Eigen::Dynamic).
template <typename Scalar, int Dim = Eigen::Dynamic>
class Demonstration {
 public:
  using Samples = Eigen::Matrix<Scalar, Dim, Eigen::Dynamic>;
  using Frame = TaskFrame<Scalar, Dim>;
  using Vector = Eigen::Matrix<Scalar, Dim, 1>;

  /// A demonstration whose P task frames are constant. `label` (e.g. "demonstration 3") prefixes every
  /// error message. Throws std::invalid_argument on N = 0, a wrong D, NaN/inf, time not strictly
  /// increasing, a quaternion off unit norm beyond the tolerance, or a malformed frame.
  Demonstration(Samples samples, std::vector<Frame> frames, SampleLayout layout = {},
                std::string label = "demonstration")
      : samples_(std::move(samples)), frames_(std::move(frames)), layout_(layout), label_(std::move(label)) {
    num_frames_ = frames_.size();
    moving_ = false;
    validate();
  }

  /// A demonstration whose task frames move: frames[p][n] is frame p at sample n (each frame needs N poses).
  Demonstration(Samples samples, const std::vector<std::vector<Frame>>& frames, SampleLayout layout = {},
                std::string label = "demonstration")
      : samples_(std::move(samples)), layout_(layout), label_(std::move(label)) {
    num_frames_ = frames.size();
    moving_ = true;
    const std::size_t n_samples = static_cast<std::size_t>(samples_.cols());
    for (std::size_t p = 0; p < frames.size(); ++p)
      check_argument(frames[p].size() == n_samples, label_, ": task frame ", p, " has ", frames[p].size(),
                     " poses but the demonstration has N = ", n_samples, " samples");
    frames_.reserve(num_frames_ * n_samples);
    for (std::size_t p = 0; p < frames.size(); ++p)
      for (const Frame& f : frames[p]) frames_.push_back(f);
    validate();
  }

  /// The samples, D×N, one column per time step.
  const Samples& samples() const noexcept { return samples_; }
  /// Sample n (column n).
  auto sample(Eigen::Index n) const noexcept { return samples_.col(n); }
  /// Dimension D.
  Eigen::Index dim() const noexcept { return samples_.rows(); }
  /// Number of samples N.
  Eigen::Index num_samples() const noexcept { return samples_.cols(); }
  /// Number of task frames P.
  std::size_t num_frames() const noexcept { return num_frames_; }
  /// True when the frames have one pose per time step.
  bool has_moving_frames() const noexcept { return moving_; }
  /// Task frame p at sample n (n is ignored for constant frames).
  const Frame& frame(std::size_t p, Eigen::Index n = 0) const noexcept {
    return moving_ ? frames_[p * static_cast<std::size_t>(samples_.cols()) + static_cast<std::size_t>(n)] : frames_[p];
  }
  /// The layout the demonstration was validated against.
  const SampleLayout& layout() const noexcept { return layout_; }
  /// The label used in error messages.
  const std::string& label() const noexcept { return label_; }

  /// The time row (1×N) when the layout has one; throws std::invalid_argument otherwise.
  Eigen::Matrix<Scalar, 1, Eigen::Dynamic> time() const {
    check_argument(layout_.time_row >= 0, label_, ": the layout has no time row");
    return samples_.row(layout_.time_row);
  }

  /// The samples seen from task frame p: column n is A_p(n)⁻¹ (x_n − b_p(n)) (the data TP-GMM learns from).
  Samples local_samples(std::size_t p) const {
    check_argument(p < num_frames_, label_, ": task frame ", p, " requested but there are ", num_frames_);
    if (!moving_) return frames_[p].to_local(samples_);
    Samples out(samples_.rows(), samples_.cols());
    for (Eigen::Index n = 0; n < samples_.cols(); ++n) out.col(n) = frame(p, n).to_local(samples_.col(n));
    return out;
  }

 private:
  void validate() {
    using std::abs;
    using std::sqrt;
    const Eigen::Index d = samples_.rows();
    const Eigen::Index n_samples = samples_.cols();
    check_argument(n_samples > 0, label_, ": no samples (N = 0)");
    check_argument(d > 0, label_, ": samples have dimension D = 0");
    check_argument(layout_.expected_dim < 0 || d == layout_.expected_dim, label_, ": samples have dimension D = ", d,
                   ", the layout expects D = ", layout_.expected_dim);
    check_argument(layout_.time_row < d, label_, ": time row ", layout_.time_row, " is outside D = ", d);
    check_argument(layout_.quaternion_row < 0 || layout_.quaternion_row + 4 <= d, label_, ": quaternion rows [",
                   layout_.quaternion_row, ", ", layout_.quaternion_row + 4, ") do not fit in D = ", d);
    check_argument(layout_.time_row < 0 || layout_.quaternion_row < 0 || layout_.time_row < layout_.quaternion_row ||
                       layout_.time_row >= layout_.quaternion_row + 4,
                   label_, ": the time row ", layout_.time_row, " lies inside the quaternion rows");
    check_argument(layout_.quaternion_tolerance >= 0.0, label_, ": negative quaternion tolerance");

    for (Eigen::Index n = 0; n < n_samples; ++n) {
      for (Eigen::Index r = 0; r < d; ++r) {
        const Scalar v = samples_(r, n);
        if (!detail::is_finite_value(v))  // the bits decide; a NaN compares false with everything
          check_argument(false, label_, ": sample ", n, ", dimension ", r,
                         v > Scalar(0) || v < Scalar(0) ? " is infinite" : " is NaN");
      }
    }
    if (layout_.time_row >= 0) {
      for (Eigen::Index n = 1; n < n_samples; ++n) {
        const Scalar t_prev = samples_(layout_.time_row, n - 1);
        const Scalar t = samples_(layout_.time_row, n);
        check_argument(t > t_prev, label_, ": time is not strictly increasing at sample ", n, " (t[", n - 1,
                       "] = ", t_prev, ", t[", n, "] = ", t, ")");
      }
    }
    if (layout_.quaternion_row >= 0) {
      const Scalar tol = Scalar(layout_.quaternion_tolerance);
      for (Eigen::Index n = 0; n < n_samples; ++n) {
        const Scalar norm = samples_.col(n).segment(layout_.quaternion_row, 4).norm();
        check_argument(abs(norm - Scalar(1)) <= tol, label_, ": the quaternion of sample ", n, " (rows ",
                       layout_.quaternion_row, "..", layout_.quaternion_row + 3, ") has norm ", norm,
                       ", off unit norm by more than the tolerance ", layout_.quaternion_tolerance);
        if (layout_.normalize_quaternions) samples_.col(n).segment(layout_.quaternion_row, 4) /= norm;
      }
      if (layout_.make_continuous) make_hemisphere_continuous(samples_.middleRows(layout_.quaternion_row, 4));
    }
    const std::size_t frame_count = moving_ ? num_frames_ * static_cast<std::size_t>(n_samples) : num_frames_;
    check_argument(frames_.size() == frame_count, label_, ": internal frame count mismatch");
    for (std::size_t i = 0; i < frames_.size(); ++i) {
      const std::size_t p = moving_ ? i / static_cast<std::size_t>(n_samples) : i;
      const Frame& f = frames_[i];
      const std::string what =
          moving_ ? make_message(label_, ": task frame ", p, " at sample ", i % static_cast<std::size_t>(n_samples))
                  : make_message(label_, ": task frame ", p);
      check_argument(f.dim() == d, what, " has dimension ", f.dim(), " but the samples have D = ", d);
      f.validate(what);
    }
  }

  Samples samples_;
  std::vector<Frame> frames_;  // P constant frames, or P×N (frame-major) moving ones
  std::size_t num_frames_ = 0;
  bool moving_ = false;
  SampleLayout layout_;
  std::string label_;
};

}  // namespace rlfd
