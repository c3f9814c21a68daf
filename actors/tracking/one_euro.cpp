#include "actors/tracking/one_euro.hpp"

#include "runtime/core/error.hpp"

#include <cmath>
#include <numbers>

namespace hullcap {

void OneEuroOptions::check() const {
  if (!(min_cutoff > 0)) throw Error("one_euro.min_cutoff: must be > 0 Hz");
  if (!(beta >= 0)) throw Error("one_euro.beta: must be >= 0 s/m");
  if (!(d_cutoff > 0)) throw Error("one_euro.d_cutoff: must be > 0 Hz");
}

namespace {
double alpha(double cutoff, double dt) {
  const double tau = 1.0 / (2 * std::numbers::pi * cutoff);
  return 1.0 / (1.0 + tau / dt);
}
}  // namespace

Joints15 OneEuroFilter::apply(const Joints15& joints, double dt) {
  if (!primed_ || !(dt > 0)) {
    x_ = joints;
    for (auto& d : dx_) d.setZero();
    primed_ = true;
    return x_;
  }
  const double ad = alpha(options_.d_cutoff, dt);
  for (int k = 0; k < kNumJoints; ++k) {
    const Eigen::Vector3d raw_dx = (joints[k] - x_[k]) / dt;
    dx_[k] = dx_[k] + ad * (raw_dx - dx_[k]);
    const double cutoff = options_.min_cutoff + options_.beta * dx_[k].norm();
    x_[k] = x_[k] + alpha(cutoff, dt) * (joints[k] - x_[k]);
  }
  return x_;
}

}  // namespace hullcap
