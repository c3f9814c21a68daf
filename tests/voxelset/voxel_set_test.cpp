#include "runtime/voxelset/voxel_set.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace hullcap {
namespace {

VoxelIds box_ids(const GridSpec& g, Eigen::Vector3i lo, Eigen::Vector3i hi) {
  VoxelIds ids;
  for (int z = lo.z(); z <= hi.z(); ++z)
    for (int y = lo.y(); y <= hi.y(); ++y)
      for (int x = lo.x(); x <= hi.x(); ++x) ids.push_back(g.index(x, y, z));
  return ids;
}

TEST(VoxelSet, CentresMatchGridSpec) {
  const GridSpec g = GridSpec::default_volume(64);
  const VoxelIds ids = {0U, 77U, 4095U, 123457U, static_cast<std::uint32_t>(g.count() - 1)};
  std::vector<Point3f> pts;
  voxel_centres(g, ids, pts);
  ASSERT_EQ(pts.size(), ids.size());
  for (std::size_t k = 0; k < ids.size(); ++k) {
    EXPECT_LT((pts[k].cast<double>() - g.centre(ids[k])).norm(), 1e-6);
  }
}

TEST(VoxelSet, InertiaOfAnElongatedBox) {
  // 1 m cube split into 100^3 cells: a 10 x 20 x 60 cell box, long along z.
  const GridSpec g = GridSpec::box({0, 0, 0}, {1, 1, 1}, 100, 100, 100);
  const VoxelIds ids = box_ids(g, {10, 20, 5}, {19, 39, 64});
  const Inertia in = inertia(g, ids);
  EXPECT_EQ(in.count, ids.size());
  EXPECT_NEAR(in.centroid.x(), 0.15, 1e-9);
  EXPECT_NEAR(in.centroid.y(), 0.30, 1e-9);
  EXPECT_NEAR(in.centroid.z(), 0.35, 1e-9);
  EXPECT_NEAR(std::abs(in.principal().z()), 1.0, 1e-9);
  // Discrete uniform variance: (n^2 - 1) / 12 cells^2.
  EXPECT_NEAR(in.eigenvalues[0], (60.0 * 60 - 1) / 12 * 1e-4, 1e-9);
  EXPECT_NEAR(in.eigenvalues[1], (20.0 * 20 - 1) / 12 * 1e-4, 1e-9);
  EXPECT_NEAR(in.eigenvalues[2], (10.0 * 10 - 1) / 12 * 1e-4, 1e-9);
  const auto [lo, hi] = in.extrema();
  EXPECT_NEAR(std::min(lo.z(), hi.z()), 0.05, 0.002);
  EXPECT_NEAR(std::max(lo.z(), hi.z()), 0.65, 0.002);
  // The point-array overload agrees.
  std::vector<Point3f> pts;
  voxel_centres(g, ids, pts);
  const Inertia ip = inertia(pts);
  EXPECT_LT((ip.centroid - in.centroid).norm(), 1e-6);
  EXPECT_NEAR(ip.eigenvalues[0], in.eigenvalues[0], 1e-7);
}

TEST(VoxelSet, InertiaOfATiltedCylinderFindsItsAxis) {
  const GridSpec g = GridSpec::box({-1, -1, -1}, {1, 1, 1}, 96, 96, 96);
  const Eigen::Vector3d axis = Eigen::Vector3d(1, 2, 2).normalized();
  const Cylinder cyl{Eigen::Vector3d(-0.4, -0.5, -0.6), axis, 1.2, 0.1};
  VoxelIds ids;
  for (std::uint32_t i = 0; i < g.count(); ++i) {
    if (cyl.contains(g.centre(i))) ids.push_back(i);
  }
  ASSERT_GT(ids.size(), 1000U);
  const Inertia in = inertia(g, ids);
  EXPECT_GT(std::abs(in.principal().dot(axis)), 0.999);
  EXPECT_LT((in.centroid - (cyl.base + axis * 0.6)).norm(), 0.01);
  EXPECT_NEAR(2 * in.half_length(), 1.2, 0.03);
  for (std::uint32_t i : ids) EXPECT_LE(cyl.distance_to_axis(g.centre(i)), 0.1 + 1e-12);
}

TEST(VoxelSet, EmptySetHasZeroInertia) {
  const Inertia in = inertia(std::span<const Point3f>{});
  EXPECT_EQ(in.count, 0U);
  EXPECT_EQ(centroid(GridSpec::default_volume(8), VoxelSpan{}), Eigen::Vector3d::Zero());
}

TEST(VoxelSet, SetAlgebra) {
  const VoxelIds a = {1, 3, 5, 7, 9};
  const VoxelIds b = {2, 3, 4, 9, 10};
  VoxelIds out;
  set_difference(a, b, out);
  EXPECT_EQ(out, (VoxelIds{1, 5, 7}));
  set_union(a, b, out);
  EXPECT_EQ(out, (VoxelIds{1, 2, 3, 4, 5, 7, 9, 10}));
  set_intersection(a, b, out);
  EXPECT_EQ(out, (VoxelIds{3, 9}));
  EXPECT_TRUE(intersects(a, b));
  EXPECT_FALSE(intersects(VoxelIds{1, 5}, VoxelIds{2, 6}));
}

TEST(VoxelSet, SphereAndCylinderMembership) {
  const GridSpec g = GridSpec::box({-1, -1, -1}, {1, 1, 1}, 64, 64, 64);
  VoxelIds all(static_cast<std::size_t>(g.count()));
  for (std::uint32_t i = 0; i < all.size(); ++i) all[i] = i;
  VoxelIds in;
  select_in(g, all, Sphere{{0, 0, 0}, 0.5}, in);
  const double cell = 2.0 / 64;
  const double expected = 4.0 / 3.0 * M_PI * 0.125 / (cell * cell * cell);
  EXPECT_NEAR(static_cast<double>(in.size()), expected, 0.02 * expected);
  select_in(g, all, Cylinder{{0, 0, -0.5}, {0, 0, 1}, 1.0, 0.25}, in);
  const double cyl = M_PI * 0.0625 * 1.0 / (cell * cell * cell);
  EXPECT_NEAR(static_cast<double>(in.size()), cyl, 0.05 * cyl);
  EXPECT_TRUE(std::is_sorted(in.begin(), in.end()));
}

TEST(VoxelSet, DistanceToSegment) {
  const Eigen::Vector3d a(0, 0, 0);
  const Eigen::Vector3d b(1, 0, 0);
  EXPECT_NEAR(distance_to_segment({0.5, 2, 0}, a, b), 2.0, 1e-12);
  EXPECT_NEAR(distance_to_segment({-3, 4, 0}, a, b), 5.0, 1e-12);
  EXPECT_NEAR(distance_to_segment({4, 0, 4}, a, b), 5.0, 1e-12);
  EXPECT_NEAR(distance_to_segment({1, 1, 0}, a, a), std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(distance_to_segment_sq({0.5F, 0, 3}, a.cast<float>(), b.cast<float>()), 9.0F, 1e-5F);
}

}  // namespace
}  // namespace hullcap
