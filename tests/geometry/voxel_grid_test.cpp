#include "runtime/geometry/voxel_grid.hpp"
#include "runtime/core/error.hpp"

#include <gtest/gtest.h>

namespace hullcap {
namespace {

TEST(GridSpec, IndexCoordsCentreRoundTrip) {
  const GridSpec g = GridSpec::default_volume(64);
  for (std::uint32_t i : {0U, 1U, 4095U, 123457U, static_cast<std::uint32_t>(g.count() - 1)}) {
    const Eigen::Vector3i c = g.coords(i);
    EXPECT_EQ(g.index(c.x(), c.y(), c.z()), i);
    Eigen::Vector3i back;
    ASSERT_TRUE(g.locate(g.centre(i), &back));
    EXPECT_EQ(back, c);
  }
  EXPECT_FALSE(g.locate({0, 0, -0.01}, nullptr));
  EXPECT_NEAR(g.centre(0, 0, 0).z(), 2.2 / 64 / 2, 1e-12);
}

TEST(GridSpec, CheckRejectsBadSpecs) {
  EXPECT_THROW(GridSpec::box({0, 0, 0}, {1, 1, 1}, 0, 4, 4).check(), Error);
  EXPECT_THROW(GridSpec::box({0, 0, 0}, {-1, 1, 1}, 4, 4, 4).check(), Error);
  EXPECT_THROW(GridSpec::default_volume(4096).check(), Error);
  EXPECT_NO_THROW(GridSpec::default_volume(256).check());
}

TEST(Occupancy, SetGetCountIndices) {
  Occupancy occ(GridSpec::default_volume(16));
  occ.set(3, 4, 5);
  occ.set(15, 15, 15);
  occ.set(0U);
  EXPECT_EQ(occ.count(), 3);
  EXPECT_TRUE(occ.get(3, 4, 5));
  EXPECT_FALSE(occ.get(4, 4, 5));
  const auto idx = occ.indices();
  ASSERT_EQ(idx.size(), 3U);
  EXPECT_EQ(idx[0], 0U);
  EXPECT_EQ(idx[2], occ.spec().index(15, 15, 15));
  occ.set(3, 4, 5, false);
  EXPECT_EQ(occ.count(), 2);
}

}  // namespace
}  // namespace hullcap
