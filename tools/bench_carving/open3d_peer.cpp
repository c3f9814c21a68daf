#include "tools/bench_carving/open3d_peer.hpp"

#include <open3d/camera/PinholeCameraParameters.h>
#include <open3d/geometry/Image.h>
#include <open3d/geometry/VoxelGrid.h>

namespace hullcap {

struct Open3dCarver::Impl {
  std::vector<cv::Mat> masks;
  std::vector<open3d::camera::PinholeCameraParameters> cameras;
  GridSpec grid;
};

Open3dCarver::Open3dCarver(const Rig& rig, const std::vector<cv::Mat>& masks, const GridSpec& grid)
    : impl_(std::make_unique<Impl>()) {
  impl_->masks = masks;
  impl_->grid = grid;
  for (const Camera& cam : rig.cameras) {
    open3d::camera::PinholeCameraParameters p;
    p.intrinsic_.SetIntrinsics(cam.width, cam.height, cam.K(0, 0), cam.K(1, 1), cam.K(0, 2),
                               cam.K(1, 2));
    Eigen::Matrix4d e = Eigen::Matrix4d::Identity();
    e.topLeftCorner<3, 3>() = cam.R;
    e.topRightCorner<3, 1>() = cam.t;
    p.extrinsic_ = e;
    impl_->cameras.push_back(p);
  }
}

Open3dCarver::~Open3dCarver() = default;

std::size_t Open3dCarver::carve() {
  const GridSpec& g = impl_->grid;
  const Eigen::Vector3d size = g.max - g.min;
  // CreateDense's `origin` is the grid's min corner (its doc says centre; 0.16's code
  // puts voxel (0, 0, 0) at origin..origin + voxel_size).
  auto voxels = open3d::geometry::VoxelGrid::CreateDense(
      g.min, Eigen::Vector3d(1, 1, 1), g.voxel_size().x(), size.x(), size.y(), size.z());
  for (std::size_t i = 0; i < impl_->cameras.size(); ++i) {
    const cv::Mat& m = impl_->masks[i];
    open3d::geometry::Image image;
    image.Prepare(m.cols, m.rows, 1, 4);
    for (int v = 0; v < m.rows; ++v) {
      auto* row = image.PointerAt<float>(0, v);
      const auto* src = m.ptr<std::uint8_t>(v);
      for (int u = 0; u < m.cols; ++u) row[u] = src[u] != 0 ? 1.0F : 0.0F;
    }
    voxels->CarveSilhouette(image, impl_->cameras[i], false);
  }
  return voxels->voxels_.size();
}

double Open3dCarver::voxel_volume() const {
  const double v = impl_->grid.voxel_size().x();
  return v * v * v;
}

}  // namespace hullcap
