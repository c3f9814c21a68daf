#include "actors/carving/synthetic.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace hullcap {

std::vector<Capsule> standing_person() {
  using V = Eigen::Vector3d;
  std::vector<Capsule> body = {
      {V(0, 0, 1.02), V(0, 0, 1.36), 0.15},   // torso
      {V(0, 0, 1.40), V(0, 0, 1.50), 0.06},   // neck
      {V(0, 0, 1.62), V(0, 0, 1.64), 0.105},  // head
      {V(0, 0, 0.95), V(0, 0, 1.00), 0.15},   // pelvis
  };
  for (double side : {-1.0, 1.0}) {
    body.push_back({V(side * 0.19, 0, 1.40), V(side * 0.26, 0.02, 1.12), 0.05});      // upper arm
    body.push_back({V(side * 0.26, 0.02, 1.12), V(side * 0.33, 0.08, 0.90), 0.04});   // forearm
    body.push_back({V(side * 0.34, 0.09, 0.86), V(side * 0.35, 0.10, 0.80), 0.045});  // hand
    body.push_back({V(side * 0.10, 0, 0.90), V(side * 0.11, 0.01, 0.50), 0.075});     // thigh
    body.push_back({V(side * 0.11, 0.01, 0.50), V(side * 0.11, 0, 0.10), 0.055});     // shin
    body.push_back({V(side * 0.11, -0.02, 0.05), V(side * 0.12, 0.14, 0.04), 0.04});  // foot
  }
  return body;
}

Rig ring_rig(const RingRigOptions& o) {
  Rig rig;
  // Focal length chosen so the 2.2 m tall volume fits the image height.
  const double focal = 0.85 * o.height * o.radius / 2.2;
  for (int i = 0; i < o.cameras; ++i) {
    const double a = 2.0 * std::numbers::pi * i / o.cameras + 0.3;
    Camera cam = look_at_camera({o.radius * std::cos(a), o.radius * std::sin(a), o.elevation},
                                {0, 0, o.target_z}, o.width, o.height, focal);
    cam.name = "cam" + std::to_string(i);
    cam.dist = {o.k1, o.k2, o.p1, o.p2, 0.0};
    rig.cameras.push_back(cam);
  }
  return rig;
}

namespace {

// Squared distance between the ray o + s d (s >= 0, |d| = 1) and segment [a, b].
double ray_segment_distance2(const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                             const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d e = b - a;
  const Eigen::Vector3d w = o - a;
  const double ee = e.dot(e), de = d.dot(e), dw = d.dot(w), ew = e.dot(w);
  double s = 0.0, t = 0.0;
  const double denom = ee - de * de;  // |d| = 1
  if (ee < 1e-18) {
    s = std::max(0.0, -dw);
  } else {
    if (denom > 1e-18) {
      s = std::max(0.0, (de * ew - ee * dw) / denom);
    }
    t = std::clamp((ew + s * de) / ee, 0.0, 1.0);
    s = std::max(0.0, t * de - dw);
  }
  return (w + s * d - t * e).squaredNorm();
}

}  // namespace

std::vector<cv::Mat> render_capsule_masks(const Rig& rig, const std::vector<Capsule>& capsules) {
  std::vector<cv::Mat> masks(static_cast<std::size_t>(rig.size()));
  for (int c = 0; c < rig.size(); ++c) {
    const Camera& cam = rig.cameras[static_cast<std::size_t>(c)];
    cv::Mat m(cam.height, cam.width, CV_8UC1, cv::Scalar(0));
    const Eigen::Vector3d o = cam.centre();
    tbb::parallel_for(0, cam.height, [&](int v) {
      auto* row = m.ptr<std::uint8_t>(v);
      for (int u = 0; u < cam.width; ++u) {
        const Eigen::Vector3d d = cam.ray({u, v});
        for (const Capsule& k : capsules) {
          if (ray_segment_distance2(o, d, k.a, k.b) <= k.radius * k.radius) {
            row[u] = 255;
            break;
          }
        }
      }
    });
    masks[static_cast<std::size_t>(c)] = m;
  }
  return masks;
}

}  // namespace hullcap
