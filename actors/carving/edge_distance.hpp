// Distances from projected voxel centres to silhouette edges, for comparing
// backends whose arithmetic differs (GPU rasterisation, float): a backend may
// differ from gold only at voxels whose centre lands near a mask change.
#pragma once

#include "runtime/geometry/camera.hpp"
#include "runtime/geometry/voxel_grid.hpp"

#include <opencv2/core.hpp>

#include <vector>

namespace hullcap {

// Distance (pixels) from the continuous image point `pixel` to the nearest
// pixel boundary across which the carving decision changes: between a
// non-zero and a zero pixel of `mask`, or between a non-zero pixel and the
// outside of the image (pixel (i, j) covers [i - 0.5, i + 0.5) x [j - 0.5,
// j + 0.5)). Returns max_px when no change lies within max_px.
double distance_to_mask_edge(const cv::Mat& mask, const Eigen::Vector2d& pixel, double max_px);

// Voxels whose centre projects, in at least one camera, within tolerance_px
// of a mask edge (distance_to_mask_edge < tolerance_px), or lies within 1e-6
// m of a camera's z = 0 plane. Outside these, every exact backend must agree.
Occupancy near_mask_edge(const Rig& rig, const std::vector<cv::Mat>& masks, const GridSpec& grid,
                         double tolerance_px);

// Voxels where a and b differ and near is not set: must be empty for a backend
// within tolerance. Returns their count; a and b must share one grid.
std::int64_t count_differences_outside(const Occupancy& a, const Occupancy& b,
                                       const Occupancy& near);

}  // namespace hullcap
