// Random rigs and masks for the carving tests (shared by the backend suite
// and the CPU kernel tests).
#pragma once

#include "runtime/geometry/camera.hpp"
#include "runtime/geometry/voxel_grid.hpp"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

namespace hullcap::testing {

// Random masks: filled ellipses plus salt noise, so every octree level and
// the leaves see mixed, empty and full footprints.
inline std::vector<cv::Mat> random_masks(const Rig& rig, std::mt19937& rng) {
  std::vector<cv::Mat> masks;
  for (const Camera& cam : rig.cameras) {
    cv::Mat m(cam.height, cam.width, CV_8UC1, cv::Scalar(0));
    std::uniform_real_distribution<double> ux(0, cam.width), uy(0, cam.height);
    std::uniform_real_distribution<double> ur(3, 0.4 * cam.height), ua(0, 180);
    std::uniform_int_distribution<int> count(1, 6), value(1, 255);
    for (int i = count(rng); i > 0; --i) {
      cv::ellipse(m, cv::Point(static_cast<int>(ux(rng)), static_cast<int>(uy(rng))),
                  cv::Size(static_cast<int>(ur(rng)), static_cast<int>(ur(rng))), ua(rng), 0, 360,
                  cv::Scalar(value(rng)), cv::FILLED);
    }
    std::bernoulli_distribution salt(0.01);
    for (int v = 0; v < m.rows; ++v) {
      for (int u = 0; u < m.cols; ++u) {
        if (salt(rng)) m.at<std::uint8_t>(v, u) = m.at<std::uint8_t>(v, u) != 0 ? 0 : 7;
      }
    }
    masks.push_back(m);
  }
  return masks;
}

// Cameras around a random box, some close enough to sit inside or beside it,
// with random lens distortion and skew.
inline Rig random_rig(const GridSpec& grid, std::mt19937& rng, int cameras) {
  std::uniform_real_distribution<double> unit(0, 1);
  Rig rig;
  const Eigen::Vector3d mid = 0.5 * (grid.min + grid.max);
  const double extent = (grid.max - grid.min).norm();
  for (int i = 0; i < cameras; ++i) {
    const double a = 2 * std::numbers::pi * unit(rng);
    const double d = extent * (0.3 + 1.5 * unit(rng));
    const Eigen::Vector3d pos =
        mid + Eigen::Vector3d(d * std::cos(a), d * std::sin(a), extent * (unit(rng) - 0.3));
    const Eigen::Vector3d target =
        mid + 0.3 * extent * Eigen::Vector3d(unit(rng) - 0.5, unit(rng) - 0.5, unit(rng) - 0.5);
    const int w = 64 + static_cast<int>(unit(rng) * 200),
              h = 48 + static_cast<int>(unit(rng) * 150);
    Camera cam = look_at_camera(pos, target, w, h, (0.5 + unit(rng)) * w);
    cam.K(0, 1) = 0.02 * (unit(rng) - 0.5) * w;
    cam.dist = {0.4 * (unit(rng) - 0.5), 0.2 * (unit(rng) - 0.5), 0.01 * (unit(rng) - 0.5),
                0.01 * (unit(rng) - 0.5), 0.05 * (unit(rng) - 0.5)};
    cam.name = "random" + std::to_string(i);
    rig.cameras.push_back(cam);
  }
  return rig;
}

}  // namespace hullcap::testing
