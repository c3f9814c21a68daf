// The One-Euro filter (Casiez et al., CHI 2012) on the 15 joints: a low-pass
// filter whose cutoff rises with speed, smoothing jitter at rest without lag
// in fast motion. Optional output smoothing for live use; off for evaluation.
#pragma once

#include "runtime/core/joints.hpp"

#include <array>

namespace hullcap {

struct OneEuroOptions {
  double min_cutoff = 1.0;  // Hz: cutoff at rest
  double beta = 0.5;        // s/m: cutoff increase per m/s of joint speed
  double d_cutoff = 1.0;    // Hz: cutoff of the speed estimate
  void check() const;       // throws hullcap::Error naming the field
};

class OneEuroFilter {
 public:
  explicit OneEuroFilter(const OneEuroOptions& options = {}) : options_(options) {}
  // Filters one frame taken dt seconds after the previous one.
  Joints15 apply(const Joints15& joints, double dt);
  void reset() { primed_ = false; }

 private:
  OneEuroOptions options_;
  bool primed_ = false;
  Joints15 x_ = zero_joints();
  Joints15 dx_ = zero_joints();
};

}  // namespace hullcap
