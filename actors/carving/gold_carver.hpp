// The per-voxel reference carver ("gold"): the carving contract evaluated
// literally, voxel by voxel, camera by camera. Slow; kept for tests and
// benchmarks as the answer every other backend is compared with.
#pragma once

#include "actors/carving/carver.hpp"

namespace hullcap {

class GoldCarver final : public Carver {
 public:
  explicit GoldCarver(const CarveOptions& options);
  void carve(const Rig& rig, const std::vector<cv::Mat>& masks, Occupancy& out) override;
  [[nodiscard]] std::string name() const override { return "gold"; }

 private:
  CarveOptions options_;
};

// The contract's pixel test for one point and camera: true iff `world`
// projects (Camera::project) to a round-half-up pixel inside the image where
// `mask` is non-zero. Shared by gold and by the fast carver's exact fallback.
bool centre_in_mask(const Camera& camera, const cv::Mat& mask, const Eigen::Vector3d& world);

}  // namespace hullcap
