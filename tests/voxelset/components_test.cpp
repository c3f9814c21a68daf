#include "runtime/voxelset/components.hpp"

#include <gtest/gtest.h>

#include <algorithm>

namespace hullcap {
namespace {

TEST(ComponentLabeler, SeparatesBlobsAndOrdersBySize) {
  const GridSpec g = GridSpec::default_volume(32);
  VoxelIds ids;
  auto add_box = [&](int x0, int y0, int z0, int s) {
    for (int z = z0; z < z0 + s; ++z)
      for (int y = y0; y < y0 + s; ++y)
        for (int x = x0; x < x0 + s; ++x) ids.push_back(g.index(x, y, z));
  };
  add_box(1, 1, 1, 2);     // 8 voxels
  add_box(10, 10, 10, 4);  // 64 voxels
  add_box(20, 2, 2, 3);    // 27 voxels
  std::sort(ids.begin(), ids.end());
  ComponentLabeler labeler;
  Components comps;
  labeler.label(g, ids, comps);
  ASSERT_EQ(comps.count(), 3U);
  EXPECT_EQ(comps.size(0), 64U);
  EXPECT_EQ(comps.size(1), 27U);
  EXPECT_EQ(comps.size(2), 8U);
  VoxelIds c0;
  comps.ids(0, ids, c0);
  EXPECT_EQ(c0.front(), g.index(10, 10, 10));
  // Small components are dropped on request.
  labeler.label(g, ids, comps, 10);
  EXPECT_EQ(comps.count(), 2U);
  EXPECT_EQ(comps.members.size(), 91U);
}

TEST(ComponentLabeler, DiagonalNeighboursAre26Connected) {
  const GridSpec g = GridSpec::default_volume(16);
  // A corner-to-corner diagonal chain is one component; a gap of one cell splits it.
  VoxelIds chain = {g.index(2, 2, 2), g.index(3, 3, 3), g.index(4, 4, 4), g.index(6, 6, 6)};
  std::sort(chain.begin(), chain.end());
  ComponentLabeler labeler;
  Components comps;
  labeler.label(g, chain, comps);
  ASSERT_EQ(comps.count(), 2U);
  EXPECT_EQ(comps.size(0), 3U);
  EXPECT_EQ(comps.size(1), 1U);
}

TEST(ComponentLabeler, GridEdgesDoNotWrapAround) {
  const GridSpec g = GridSpec::default_volume(8);
  // (7,0,0) and (0,1,0) are adjacent in linear index but not in space.
  const VoxelIds ids = {g.index(7, 0, 0), g.index(0, 1, 0)};
  ComponentLabeler labeler;
  Components comps;
  labeler.label(g, ids, comps);
  EXPECT_EQ(comps.count(), 2U);
}

TEST(ComponentLabeler, ReusedAcrossCallsAndGrids) {
  ComponentLabeler labeler;
  Components comps;
  const GridSpec g = GridSpec::default_volume(16);
  const VoxelIds a = {g.index(1, 1, 1), g.index(2, 1, 1)};
  const VoxelIds b = {g.index(2, 1, 1), g.index(5, 5, 5)};
  labeler.label(g, a, comps);
  EXPECT_EQ(comps.count(), 1U);
  // Stale marks of the first call must not join (1,1,1) into the second set.
  labeler.label(g, b, comps);
  EXPECT_EQ(comps.count(), 2U);
  const GridSpec g2 = GridSpec::default_volume(24);
  labeler.label(g2, VoxelIds{g2.index(23, 23, 23)}, comps);
  EXPECT_EQ(comps.count(), 1U);
  labeler.label(g2, VoxelIds{}, comps);
  EXPECT_EQ(comps.count(), 0U);
}

TEST(ComponentLabeler, NearestComponentToPointAndSet) {
  const GridSpec g = GridSpec::default_volume(32);
  const VoxelIds ids = {g.index(2, 2, 2), g.index(3, 2, 2), g.index(20, 20, 20)};
  ComponentLabeler labeler;
  Components comps;
  labeler.label(g, ids, comps);
  ASSERT_EQ(comps.count(), 2U);
  std::vector<Point3f> pts;
  voxel_centres(g, ids, pts);
  double d = -1;
  const int near_far = nearest_component(comps, pts, g.centre(19, 19, 19), &d);
  ASSERT_GE(near_far, 0);
  EXPECT_EQ(comps.size(static_cast<std::size_t>(near_far)), 1U);
  EXPECT_GT(d, 0.0);
  const std::vector<Point3f> ref = {g.centre(4, 2, 2).cast<float>()};
  const int near_pair = nearest_component(comps, pts, ref);
  EXPECT_EQ(comps.size(static_cast<std::size_t>(near_pair)), 2U);
  EXPECT_EQ(nearest_component(Components{}, pts, ref), -1);
}

}  // namespace
}  // namespace hullcap
