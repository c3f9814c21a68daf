// Calibrated pinhole cameras (OpenCV model) and the rig of all cameras, with
// rig.yaml reading and writing in OpenCV FileStorage format.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace hullcap {

// OpenCV camera model: x_cam = R x_world + t, x right, y down, z forward;
// distortion k1 k2 p1 p2 k3. Pixel centres at integer coordinates (OpenCV).
struct Camera {
  std::string name;  // e.g. "cam0"
  int width = 0;     // pixels
  int height = 0;    // pixels
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  std::array<double, 5> dist{0, 0, 0, 0, 0};        // k1 k2 p1 p2 k3
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // cam_from_world rotation
  Eigen::Vector3d t = Eigen::Vector3d::Zero();      // cam_from_world translation, metres

  [[nodiscard]] Eigen::Vector3d to_camera(const Eigen::Vector3d& world) const {
    return R * world + t;
  }
  // Camera centre in world coordinates.
  [[nodiscard]] Eigen::Vector3d centre() const { return -R.transpose() * t; }
  // Applies lens distortion to normalised coordinates (x/z, y/z).
  [[nodiscard]] Eigen::Vector2d distort(const Eigen::Vector2d& normalised) const;
  // Inverse of distort by fixed-point iteration (as cv::undistortPoints).
  [[nodiscard]] Eigen::Vector2d undistort(const Eigen::Vector2d& distorted_normalised) const;
  // Projects a world point to pixels with distortion; nullopt if behind the camera.
  [[nodiscard]] std::optional<Eigen::Vector2d> project(const Eigen::Vector3d& world) const;
  // Unit ray direction in world coordinates through pixel (u, v), distortion removed.
  [[nodiscard]] Eigen::Vector3d ray(const Eigen::Vector2d& pixel) const;
  [[nodiscard]] bool has_distortion() const;
};

struct Rig {
  std::vector<Camera> cameras;
  [[nodiscard]] int size() const { return static_cast<int>(cameras.size()); }
};

// rig.yaml (OpenCV FileStorage):
//   cameras: [ { name, width, height, K (3x3), dist (1x5), R (3x3), t (3x1) }, ... ]
// Throws hullcap::Error naming the file and field on malformed input.
Rig read_rig(const std::filesystem::path& file);
// The same from the file's text; `where` names it in errors.
Rig parse_rig(const std::string& text, const std::string& where);
void write_rig(const Rig& rig, const std::filesystem::path& file);

// Builds a camera at `position` looking at `target` with world z up.
Camera look_at_camera(const Eigen::Vector3d& position, const Eigen::Vector3d& target, int width,
                      int height, double focal_px);

}  // namespace hullcap
