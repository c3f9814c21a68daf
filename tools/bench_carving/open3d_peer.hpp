// Open3D 0.16's VoxelGrid::CarveSilhouette on our rig and masks, as a
// benchmark peer. Open3D keeps a voxel if any of its 8 corners projects into
// the mask, needs float32 masks, has no lens distortion and cubic voxels only.
#pragma once

#include "runtime/geometry/camera.hpp"
#include "runtime/geometry/voxel_grid.hpp"

#include <opencv2/core.hpp>

#include <cstddef>
#include <memory>
#include <vector>

namespace hullcap {

class Open3dCarver {
 public:
  // Cubic voxels of grid.voxel_size().x() over grid's box (so a 2 x 2 x 2.2 m
  // box at 128 per metre-pair axis carves 128 x 128 x 141 voxels).
  Open3dCarver(const Rig& rig, const std::vector<cv::Mat>& masks, const GridSpec& grid);
  ~Open3dCarver();
  // One reconstruction, float32 mask conversion included; returns voxels kept.
  std::size_t carve();
  // Cubic metres per Open3D voxel (its grid differs from ours: compare volumes).
  [[nodiscard]] double voxel_volume() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hullcap
