// CPU item buffer: each surface voxel is splatted into every camera's z-buffer
// as a square of its projected size carrying (depth, id) in one 64-bit word,
// so the depth test is a single min(); the words left are the visible ids.
// The squares are computed in double at the baseline ISA and written in
// batches, 4 pixels per instruction with AVX2 where the CPU has it (chosen at
// run time); the result does not depend on the kernel or the thread count.
#pragma once

#include "actors/visibility/visibility.hpp"

#include <memory>

namespace hullcap {

class CpuVisibility final : public Visibility {
 public:
  // portable: never the AVX2 splat (tests compare the two).
  explicit CpuVisibility(const VisibilityOptions& options, bool portable = false);
  ~CpuVisibility() override;
  void compute(const Rig& rig, const Occupancy& hull, const std::vector<cv::Mat>& skin_masks,
               ReconstructionSets& out) override;
  [[nodiscard]] std::string name() const override { return "cpu"; }
  // Whether this instance splats with AVX2.
  [[nodiscard]] bool uses_avx2() const;

 private:
  struct Impl;
  VisibilityOptions options_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hullcap
