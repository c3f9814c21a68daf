// The fast CPU carver: coarse-to-fine over an octree of voxel blocks. A block's
// voxel centres are bounded in each image (interval arithmetic through the
// lens distortion), tested against 4x4-tile summaries of the mask: wholly
// outside -> carved; wholly inside -> that camera is dropped for the subtree;
// otherwise recurse. Leaves test each voxel centre; a projection that lands
// within 1e-7 px of a pixel-rounding boundary is recomputed with exactly
// gold's arithmetic, so the result is bit-identical to GoldCarver.
#pragma once

#include "actors/carving/carver.hpp"
#include "actors/carving/mask_tiles.hpp"

#include <memory>

namespace hullcap {

class CpuCarver final : public Carver {
 public:
  explicit CpuCarver(const CarveOptions& options);
  ~CpuCarver() override;
  void carve(const Rig& rig, const std::vector<cv::Mat>& masks, Occupancy& out) override;
  [[nodiscard]] std::string name() const override { return "cpu"; }

  struct Stats {
    std::int64_t nodes = 0;        // octree nodes visited
    std::int64_t leaf_tests = 0;   // voxel x camera centre tests at leaves
    std::int64_t exact_tests = 0;  // of which recomputed with gold's arithmetic
  };
  // Counters of the last carve() (for profiling and tests).
  [[nodiscard]] Stats last_stats() const;

 private:
  struct Impl;
  CarveOptions options_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hullcap
