// Voxel sets for shape analysis: sorted linear voxel indices over a GridSpec,
// or world-point arrays, with the geometry the tracker needs (centroid,
// inertia ellipsoid, set algebra, sphere / cylinder / segment membership).
#pragma once

#include "runtime/geometry/voxel_grid.hpp"

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

namespace hullcap {

// A voxel set: linear indices (GridSpec::index), ascending, no duplicates.
using VoxelIds = std::vector<std::uint32_t>;
using VoxelSpan = std::span<const std::uint32_t>;
using Point3f = Eigen::Vector3f;

// World centres of ids, written to out (resized; its capacity is reused).
void voxel_centres(const GridSpec& grid, VoxelSpan ids, std::vector<Point3f>& out);

// Mean of the points / voxel centres; (0,0,0) for an empty set.
Eigen::Vector3d centroid(std::span<const Point3f> points);
Eigen::Vector3d centroid(const GridSpec& grid, VoxelSpan ids);

// The inertia ellipsoid of a point set: its centroid, covariance and principal
// axes (Eigen::SelfAdjointEigenSolver), largest variance first.
struct Inertia {
  std::size_t count = 0;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  Eigen::Vector3d eigenvalues = Eigen::Vector3d::Zero();  // variances (m^2), descending
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();     // unit columns matching eigenvalues

  [[nodiscard]] Eigen::Vector3d principal() const { return axes.col(0); }
  // Half-length (m) along the principal axis of a uniform rod with the same
  // variance: sqrt(3 * lambda_0). Robust to a few stray voxels at the ends.
  [[nodiscard]] double half_length() const;
  // The two extrema points of the ellipsoid along the principal axis:
  // centroid -/+ half_length() * principal().
  [[nodiscard]] std::pair<Eigen::Vector3d, Eigen::Vector3d> extrema() const;
};
Inertia inertia(std::span<const Point3f> points);
Inertia inertia(const GridSpec& grid, VoxelSpan ids);

// Set algebra on sorted id sets; out is cleared first (its capacity is reused).
void set_difference(VoxelSpan a, VoxelSpan b, VoxelIds& out);
void set_union(VoxelSpan a, VoxelSpan b, VoxelIds& out);
void set_intersection(VoxelSpan a, VoxelSpan b, VoxelIds& out);
[[nodiscard]] bool intersects(VoxelSpan a, VoxelSpan b);

struct Sphere {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  // world metres
  double radius = 0;                                 // metres
  [[nodiscard]] bool contains(const Eigen::Vector3d& p) const {
    return (p - centre).squaredNorm() <= radius * radius;
  }
};

// A finite cylinder from base along a unit axis.
struct Cylinder {
  Eigen::Vector3d base = Eigen::Vector3d::Zero();   // centre of the first cap, world metres
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  // unit direction from base to the other cap
  double length = 0;                                // metres
  double radius = 0;                                // metres
  [[nodiscard]] Eigen::Vector3d far_cap() const { return base + axis * length; }
  [[nodiscard]] bool contains(const Eigen::Vector3d& p) const;
  // Distance (m) of p from the cylinder's infinite axis line.
  [[nodiscard]] double distance_to_axis(const Eigen::Vector3d& p) const;
};

// The members of ids whose centres lie in the shape, in order.
void select_in(const GridSpec& grid, VoxelSpan ids, const Sphere& s, VoxelIds& out);
void select_in(const GridSpec& grid, VoxelSpan ids, const Cylinder& c, VoxelIds& out);

// Euclidean distance from p to the segment [a, b] (a point when a == b).
double distance_to_segment(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                           const Eigen::Vector3d& b);
float distance_to_segment_sq(const Point3f& p, const Point3f& a, const Point3f& b);

}  // namespace hullcap
