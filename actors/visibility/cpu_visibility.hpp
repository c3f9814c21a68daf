// CPU item buffer: each surface voxel is splatted into every camera's z-buffer
// as a square of its projected size carrying (depth, id) in one 64-bit word,
// so the depth test is a single min(); the words left are the visible ids.
#pragma once

#include "actors/visibility/visibility.hpp"

#include <memory>

namespace hullcap {

class CpuVisibility final : public Visibility {
 public:
  explicit CpuVisibility(const VisibilityOptions& options);
  ~CpuVisibility() override;
  void compute(const Rig& rig, const Occupancy& hull, const std::vector<cv::Mat>& skin_masks,
               ReconstructionSets& out) override;
  [[nodiscard]] std::string name() const override { return "cpu"; }

 private:
  struct Impl;
  VisibilityOptions options_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hullcap
