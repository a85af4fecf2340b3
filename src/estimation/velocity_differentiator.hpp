// Joint velocities from sampled encoder angles: a first-order filtered difference that is robust
// to the loop running faster than the encoder broadcast (torso boards broadcast every 4 ms, head
// boards every 5 ms), where most cycles see the same sample repeated.
#pragma once

#include <Eigen/Core>
#include <cmath>

namespace gazestab::est {

struct VelocityDifferentiatorParams {
  /// Time constant of the first-order low-pass on the raw difference, s (for the torso:
  /// [estimation] encoder_filter_time_constant_s in the settings schema).
  /// 0 disables the filter (raw difference).
  double time_constant_s = 0.02;
  /// A sample repeated for longer than this is taken as a joint at rest (raw velocity 0); a
  /// repeat shorter than it is a broadcast not yet refreshed and keeps the last raw velocity.
  /// Set to 2-3 broadcast periods (the torso broadcasts every 4 ms).
  double max_hold_s = 0.012;
};

/// q_dot estimate of N joints. Per joint: when the sample changes, the raw velocity is the change
/// over the time elapsed since the previous distinct sample (not over one loop dt); it is then
/// low-passed, v += dt/(tau + dt) (raw - v). Fixed size, no heap.
template <int N>
class VelocityDifferentiator {
 public:
  using Vector = Eigen::Matrix<double, N, 1>;

  explicit VelocityDifferentiator(const VelocityDifferentiatorParams& params = {}) noexcept
      : params_(params) {}

  /// Forget the history; the next sample initializes it with velocity 0.
  void reset() noexcept {
    initialized_ = false;
    q_last_.setZero();
    elapsed_.setZero();
    raw_.setZero();
    q_dot_.setZero();
  }

  /// \param[in] q   newest sample, rad (a non-finite component is skipped for that joint).
  /// \param[in] dt  loop period since the previous call, s (> 0, else nothing changes).
  /// \return the filtered velocity, rad/s.
  const Vector& update(const Vector& q, double dt) noexcept {
    if (!(dt > 0.0) || !std::isfinite(dt)) return q_dot_;
    if (!initialized_) {
      for (int i = 0; i < N; ++i) q_last_(i) = std::isfinite(q(i)) ? q(i) : 0.0;
      elapsed_.setZero();
      initialized_ = true;
      return q_dot_;
    }
    const double alpha = dt / (params_.time_constant_s + dt);
    for (int i = 0; i < N; ++i) {
      elapsed_(i) += dt;
      if (std::isfinite(q(i)) && q(i) != q_last_(i)) {
        raw_(i) = (q(i) - q_last_(i)) / elapsed_(i);
        q_last_(i) = q(i);
        elapsed_(i) = 0.0;
      } else if (elapsed_(i) > params_.max_hold_s) {
        raw_(i) = 0.0;
      }
      q_dot_(i) += alpha * (raw_(i) - q_dot_(i));
    }
    return q_dot_;
  }

  const Vector& q_dot() const noexcept { return q_dot_; }

 private:
  VelocityDifferentiatorParams params_;
  bool initialized_ = false;
  Vector q_last_ = Vector::Zero();
  Vector elapsed_ = Vector::Zero();
  Vector raw_ = Vector::Zero();
  Vector q_dot_ = Vector::Zero();
};

}  // namespace gazestab::est
