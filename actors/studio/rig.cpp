#include "actors/studio/rig.hpp"

#include "runtime/core/error.hpp"

#include <algorithm>
#include <cmath>
#include <random>

namespace hullcap {

void RigOptions::check() const {
  if (cameras < 3 || cameras > 16) {
    throw Error(fmt::format("rig: cameras must be in 3..16, got {}", cameras));
  }
  if (width < 320 || width > 1280 || height < 240 || height > 720) {
    throw Error(
        fmt::format("rig: size must be within 320x240..1280x720, got {}x{}", width, height));
  }
  if (!(radius > 1.6 && radius < 20)) {
    throw Error(fmt::format("rig: radius must be in (1.6, 20) metres, got {}", radius));
  }
  if (!(camera_height > 0.2 && camera_height < 5)) {
    throw Error(
        fmt::format("rig: camera_height must be in (0.2, 5) metres, got {}", camera_height));
  }
  if (!(hfov_deg >= 30 && hfov_deg <= 110)) {
    throw Error(fmt::format("rig: hfov_deg must be in [30, 110], got {}", hfov_deg));
  }
  if (!(k1 >= -0.3 && k1 <= 0.3))
    throw Error(fmt::format("rig: k1 must be in [-0.3, 0.3], got {}", k1));
  if (!(jitter >= 0 && jitter <= 3))
    throw Error(fmt::format("rig: jitter must be in [0, 3], got {}", jitter));
  if (!(yaw_deg >= -360 && yaw_deg <= 360)) {
    throw Error(fmt::format("rig: yaw_deg must be in [-360, 360] degrees, got {}", yaw_deg));
  }
  if (margin_px < 0) throw Error(fmt::format("rig: margin_px must be >= 0, got {}", margin_px));
  volume.check();
}

namespace {

std::array<Eigen::Vector3d, 8> corners(const GridSpec& v) {
  std::array<Eigen::Vector3d, 8> out;
  for (int i = 0; i < 8; ++i) {
    out[static_cast<std::size_t>(i)] = {(i & 1) ? v.max.x() : v.min.x(),
                                        (i & 2) ? v.max.y() : v.min.y(),
                                        (i & 4) ? v.max.z() : v.min.z()};
  }
  return out;
}

}  // namespace

bool volume_visible(const Camera& cam, const GridSpec& volume, double margin_px) {
  for (const auto& c : corners(volume)) {
    const auto p = cam.project(c);
    if (!p) return false;
    if (p->x() < margin_px || p->y() < margin_px || p->x() > cam.width - 1 - margin_px ||
        p->y() > cam.height - 1 - margin_px) {
      return false;
    }
  }
  return true;
}

Rig make_rig(const RigOptions& o) {
  o.check();
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  const double j = o.jitter;
  Rig rig;
  for (int i = 0; i < o.cameras; ++i) {
    const double angle =
        2.0 * M_PI * i / o.cameras + o.yaw_deg * M_PI / 180.0 + j * uni(rng) * 3.0 * M_PI / 180.0;
    const double r = o.radius + j * 0.1 * uni(rng);
    const double h = o.camera_height + j * 0.1 * uni(rng);
    const Eigen::Vector3d position(r * std::cos(angle), r * std::sin(angle), h);
    const Eigen::Vector3d target(j * 0.05 * uni(rng), j * 0.05 * uni(rng),
                                 o.target_height + j * 0.05 * uni(rng));
    const double hfov = (o.hfov_deg + j * 2.0 * uni(rng)) * M_PI / 180.0;
    double focal = 0.5 * o.width / std::tan(0.5 * hfov);
    Camera cam = look_at_camera(position, target, o.width, o.height, focal);
    cam.name = fmt::format("cam{}", i);
    // Webcam lenses: mild barrel distortion, a principal point a few pixels
    // off centre, square pixels.
    cam.dist = {o.k1 * (1.0 + 0.15 * j * uni(rng)), 0.01 * j * uni(rng), 0.0005 * j * uni(rng),
                0.0005 * j * uni(rng), 0.0};
    const double cx = cam.K(0, 2) + j * 0.01 * o.width * uni(rng);
    const double cy = cam.K(1, 2) + j * 0.01 * o.height * uni(rng);
    // Widen the view (shorter focal) until the capture volume fits: wide
    // 16:9 sizes need it at webcam distances.
    for (int step = 0; step < 60; ++step) {
      cam.K(0, 0) = cam.K(1, 1) = focal;
      cam.K(0, 2) = cx;
      cam.K(1, 2) = cy;
      if (volume_visible(cam, o.volume, o.margin_px)) break;
      focal *= 0.98;
    }
    if (!volume_visible(cam, o.volume, o.margin_px)) {
      throw Error(fmt::format(
          "rig: camera {} cannot see the whole capture volume from radius {} m, height {} m; "
          "use a larger radius",
          i, o.radius, o.camera_height));
    }
    rig.cameras.push_back(std::move(cam));
  }
  return rig;
}

}  // namespace hullcap
