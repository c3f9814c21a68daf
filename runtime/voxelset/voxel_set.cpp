#include "runtime/voxelset/voxel_set.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>

namespace hullcap {

void voxel_centres(const GridSpec& grid, VoxelSpan ids, std::vector<Point3f>& out) {
  out.resize(ids.size());
  const Eigen::Vector3d s = grid.voxel_size();
  const Eigen::Vector3d o = grid.min + 0.5 * s;
  const auto nx = static_cast<std::uint32_t>(grid.nx);
  const auto ny = static_cast<std::uint32_t>(grid.ny);
  for (std::size_t k = 0; k < ids.size(); ++k) {
    const std::uint32_t i = ids[k];
    const std::uint32_t r = i / nx;
    out[k] = Point3f(static_cast<float>(o.x() + s.x() * (i - r * nx)),
                     static_cast<float>(o.y() + s.y() * (r % ny)),
                     static_cast<float>(o.z() + s.z() * (r / ny)));
  }
}

Eigen::Vector3d centroid(std::span<const Point3f> points) {
  if (points.empty()) return Eigen::Vector3d::Zero();
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const Point3f& p : points) sum += p.cast<double>();
  return sum / static_cast<double>(points.size());
}

Eigen::Vector3d centroid(const GridSpec& grid, VoxelSpan ids) {
  if (ids.empty()) return Eigen::Vector3d::Zero();
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (std::uint32_t i : ids) sum += grid.centre(i);
  return sum / static_cast<double>(ids.size());
}

double Inertia::half_length() const { return std::sqrt(3.0 * std::max(0.0, eigenvalues[0])); }

std::pair<Eigen::Vector3d, Eigen::Vector3d> Inertia::extrema() const {
  const Eigen::Vector3d d = principal() * half_length();
  return {centroid - d, centroid + d};
}

namespace {

Inertia from_moments(std::size_t n, const Eigen::Vector3d& sum, const Eigen::Matrix3d& sum_sq) {
  Inertia out;
  out.count = n;
  if (n == 0) return out;
  const double inv = 1.0 / static_cast<double>(n);
  out.centroid = sum * inv;
  out.covariance = sum_sq * inv - out.centroid * out.centroid.transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(out.covariance);
  // Eigen sorts ascending; the principal axis (largest variance) goes first.
  for (int k = 0; k < 3; ++k) {
    out.eigenvalues[k] = es.eigenvalues()[2 - k];
    out.axes.col(k) = es.eigenvectors().col(2 - k);
  }
  return out;
}

}  // namespace

Inertia inertia(std::span<const Point3f> points) {
  if (points.empty()) return {};
  // Moments about the first point keep float input from losing precision.
  const Eigen::Vector3d ref = points[0].cast<double>();
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d sq = Eigen::Matrix3d::Zero();
  for (const Point3f& pf : points) {
    const Eigen::Vector3d p = pf.cast<double>() - ref;
    sum += p;
    sq.noalias() += p * p.transpose();
  }
  Inertia out = from_moments(points.size(), sum, sq);
  out.centroid += ref;
  return out;
}

Inertia inertia(const GridSpec& grid, VoxelSpan ids) {
  if (ids.empty()) return {};
  const Eigen::Vector3d ref = grid.centre(ids[0]);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d sq = Eigen::Matrix3d::Zero();
  for (std::uint32_t i : ids) {
    const Eigen::Vector3d p = grid.centre(i) - ref;
    sum += p;
    sq.noalias() += p * p.transpose();
  }
  Inertia out = from_moments(ids.size(), sum, sq);
  out.centroid += ref;
  return out;
}

void set_difference(VoxelSpan a, VoxelSpan b, VoxelIds& out) {
  out.clear();
  std::set_difference(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(out));
}

void set_union(VoxelSpan a, VoxelSpan b, VoxelIds& out) {
  out.clear();
  std::set_union(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(out));
}

void set_intersection(VoxelSpan a, VoxelSpan b, VoxelIds& out) {
  out.clear();
  std::set_intersection(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(out));
}

bool intersects(VoxelSpan a, VoxelSpan b) {
  auto i = a.begin();
  auto j = b.begin();
  while (i != a.end() && j != b.end()) {
    if (*i < *j) {
      ++i;
    } else if (*j < *i) {
      ++j;
    } else {
      return true;
    }
  }
  return false;
}

bool Cylinder::contains(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d d = p - base;
  const double t = d.dot(axis);
  if (t < 0 || t > length) return false;
  return (d - t * axis).squaredNorm() <= radius * radius;
}

double Cylinder::distance_to_axis(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d d = p - base;
  return (d - d.dot(axis) * axis).norm();
}

void select_in(const GridSpec& grid, VoxelSpan ids, const Sphere& s, VoxelIds& out) {
  out.clear();
  for (std::uint32_t i : ids) {
    if (s.contains(grid.centre(i))) out.push_back(i);
  }
}

void select_in(const GridSpec& grid, VoxelSpan ids, const Cylinder& c, VoxelIds& out) {
  out.clear();
  for (std::uint32_t i : ids) {
    if (c.contains(grid.centre(i))) out.push_back(i);
  }
}

double distance_to_segment(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                           const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

float distance_to_segment_sq(const Point3f& p, const Point3f& a, const Point3f& b) {
  const Point3f ab = b - a;
  const float len2 = ab.squaredNorm();
  const float t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0F, 1.0F) : 0.0F;
  return (a + t * ab - p).squaredNorm();
}

}  // namespace hullcap
