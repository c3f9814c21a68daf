// The studio's virtual webcam rig: N cameras evenly around the capture volume
// at webcam height, looking at its centre, with plausible intrinsics.
#pragma once

#include "runtime/geometry/camera.hpp"
#include "runtime/geometry/voxel_grid.hpp"

#include <cstdint>

namespace hullcap {

struct RigOptions {
  int cameras = 4;             // count, 3..16
  int width = 640;             // pixels, 320..1280
  int height = 480;            // pixels, 240..720
  double radius = 3.3;         // metres from the volume centre (horizontal)
  double camera_height = 2.0;  // metres above the floor
  double target_height = 1.0;  // metres: the point every camera looks at is (0, 0, this)
  double hfov_deg = 65.0;      // degrees: nominal horizontal field of view
  double k1 = -0.08;           // radial distortion (normalised units), mild barrel
  double jitter = 1.0;         // ratio: 0 = perfectly regular rig, 1 = webcam-like variations
  double yaw_deg = 0;          // degrees: the whole ring turned counter-clockwise (cam0 off +x)
  std::uint64_t seed = 1;      // per-camera variations
  // The focal length is reduced where needed so that this whole box (the
  // default capture volume) stays inside every image with a margin.
  GridSpec volume = GridSpec::default_volume(8);
  double margin_px = 8;  // pixels kept free around the projected volume

  void check() const;  // throws hullcap::Error naming the bad field
};

// Cameras named cam0..cam<N-1>, cam0 on the +x axis turned by yaw_deg, going
// counter-clockwise.
Rig make_rig(const RigOptions& options);

// True when every corner of `volume` projects inside the camera's image with
// `margin_px` to spare.
bool volume_visible(const Camera& cam, const GridSpec& volume, double margin_px);

}  // namespace hullcap
