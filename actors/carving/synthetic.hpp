// Synthetic silhouettes for tests and benchmarks: a standing person made of
// capsules, a ring of cameras around the capture volume, and masks rendered by
// casting each pixel's ray (lens distortion included) against the capsules.
#pragma once

#include "runtime/geometry/camera.hpp"

#include <opencv2/core.hpp>

#include <vector>

namespace hullcap {

struct Capsule {
  Eigen::Vector3d a;  // segment end, world metres
  Eigen::Vector3d b;  // segment end, world metres (a == b: a sphere)
  double radius;      // metres
};

// A 1.75 m person standing at the origin, arms slightly away from the body.
std::vector<Capsule> standing_person();

struct RingRigOptions {
  int cameras = 4;         // count, evenly spaced in azimuth
  int width = 640;         // pixels
  int height = 480;        // pixels
  double radius = 3.2;     // distance from the volume axis, metres
  double elevation = 1.6;  // camera height above the floor, metres
  double target_z = 1.0;   // height of the point every camera looks at, metres
  double k1 = 0.0;         // radial distortion of every camera (OpenCV k1)
  double k2 = 0.0;         // radial distortion (OpenCV k2)
  double p1 = 0.0;         // tangential distortion (OpenCV p1)
  double p2 = 0.0;         // tangential distortion (OpenCV p2)
};

// Cameras on a circle around the default volume, each seeing all of it.
Rig ring_rig(const RingRigOptions& options);

// One CV_8UC1 mask per camera: 255 where the pixel's ray hits a capsule.
std::vector<cv::Mat> render_capsule_masks(const Rig& rig, const std::vector<Capsule>& capsules);

}  // namespace hullcap
