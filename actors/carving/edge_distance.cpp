#include "actors/carving/edge_distance.hpp"

#include "runtime/core/error.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <bit>
#include <cmath>

namespace hullcap {

namespace {

bool pixel_on(const cv::Mat& mask, int u, int v) {
  if (u < 0 || v < 0 || u >= mask.cols || v >= mask.rows) return false;
  return mask.at<std::uint8_t>(v, u) != 0;
}

}  // namespace

double distance_to_mask_edge(const cv::Mat& mask, const Eigen::Vector2d& pixel, double max_px) {
  HULLCAP_CHECK(mask.type() == CV_8UC1, "mask must be CV_8UC1");
  if (!pixel.allFinite()) return 0.0;
  const double pu = std::floor(pixel.x() + 0.5), pv = std::floor(pixel.y() + 0.5);
  const double span = 2.0 * (mask.cols + mask.rows) + max_px + 2.0;
  // Far outside the image the decision (carved) cannot change within max_px.
  if (pu < -span || pv < -span || pu > span || pv > span) return max_px;
  const int u0 = static_cast<int>(pu), v0 = static_cast<int>(pv);
  const bool here = pixel_on(mask, u0, v0);
  const int r = static_cast<int>(std::ceil(max_px)) + 1;
  double best = max_px;
  for (int dv = -r; dv <= r; ++dv) {
    for (int du = -r; du <= r; ++du) {
      const int u = u0 + du, v = v0 + dv;
      if (pixel_on(mask, u, v) == here) continue;
      // Distance from the point to the square of pixel (u, v).
      const double ex = std::max({u - 0.5 - pixel.x(), 0.0, pixel.x() - (u + 0.5)});
      const double ey = std::max({v - 0.5 - pixel.y(), 0.0, pixel.y() - (v + 0.5)});
      best = std::min(best, std::sqrt(ex * ex + ey * ey));
    }
  }
  return best;
}

Occupancy near_mask_edge(const Rig& rig, const std::vector<cv::Mat>& masks, const GridSpec& grid,
                         double tolerance_px) {
  HULLCAP_CHECK(static_cast<int>(masks.size()) == rig.size(), "one mask per camera");
  Occupancy near(grid);
  std::vector<std::uint8_t> flags(static_cast<std::size_t>(grid.count()), 0);
  tbb::parallel_for(0, grid.nz, [&](int z) {
    for (int y = 0; y < grid.ny; ++y) {
      for (int x = 0; x < grid.nx; ++x) {
        const Eigen::Vector3d c = grid.centre(x, y, z);
        for (int i = 0; i < rig.size(); ++i) {
          const Camera& cam = rig.cameras[static_cast<std::size_t>(i)];
          const double depth = cam.to_camera(c).z();
          bool is_near = std::abs(depth) < 1e-6;
          if (!is_near && depth > 0) {
            const auto p = cam.project(c);
            is_near = p && distance_to_mask_edge(masks[static_cast<std::size_t>(i)], *p,
                                                 tolerance_px) < tolerance_px;
          }
          if (is_near) {
            flags[grid.index(x, y, z)] = 1;
            break;
          }
        }
      }
    }
  });
  for (std::uint32_t i = 0; i < flags.size(); ++i) {
    if (flags[i] != 0) near.set(i);
  }
  return near;
}

std::int64_t count_differences_outside(const Occupancy& a, const Occupancy& b,
                                       const Occupancy& near) {
  HULLCAP_CHECK(a.spec() == b.spec() && a.spec() == near.spec(), "occupancies on different grids");
  std::int64_t n = 0;
  for (std::size_t w = 0; w < a.words().size(); ++w) {
    n += std::popcount((a.words()[w] ^ b.words()[w]) & ~near.words()[w]);
  }
  return n;
}

}  // namespace hullcap
