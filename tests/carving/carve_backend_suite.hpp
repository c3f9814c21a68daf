// One test body for every carving backend (after OpenCV G-API's pattern):
// include this, then INSTANTIATE_TEST_SUITE_P(<Prefix>, CarveBackendTest,
// ::testing::Values(CarveBackend::k...)). gold and cpu must equal gold
// exactly; a backend with other arithmetic (egl) may differ only at voxels
// whose centre projects within edge_tolerance_px(backend) of a mask edge.
#pragma once

#include "actors/carving/carver.hpp"
#include "actors/carving/edge_distance.hpp"
#include "actors/carving/gold_carver.hpp"
#include "actors/carving/synthetic.hpp"
#include "tests/carving/random_scenes.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <random>

namespace hullcap::testing {

// Sub-pixel distance within which a backend may disagree with gold.
inline double edge_tolerance_px(CarveBackend backend) {
  return backend == CarveBackend::kEgl ? 0.05 : 0.0;
}

class CarveBackendTest : public ::testing::TestWithParam<CarveBackend> {
 protected:
  // The backend under test for `grid`, or nullptr after GTEST_SKIP when the
  // backend is unavailable here (EGL without a display).
  std::unique_ptr<Carver> make(const GridSpec& grid) {
    CarveOptions o;
    o.grid = grid;
    o.backend = GetParam();
    auto c = Carver::create(o);
    if (!c.ok()) return nullptr;
    return std::move(c.value());
  }

  // Carves with the backend and with gold; asserts they agree (within the
  // backend's edge tolerance). Returns the backend's occupancy.
  Occupancy expect_matches_gold(const Rig& rig, const std::vector<cv::Mat>& masks,
                                const GridSpec& grid) {
    Occupancy got;
    auto carver = make(grid);
    if (!carver) {
      ADD_FAILURE() << "backend " << to_string(GetParam()) << " unavailable";
      return got;
    }
    carver->carve(rig, masks, got);
    CarveOptions go;
    go.grid = grid;
    go.backend = CarveBackend::kGold;
    GoldCarver gold(go);
    Occupancy want;
    gold.carve(rig, masks, want);
    const double tol = edge_tolerance_px(GetParam());
    if (tol == 0.0) {
      EXPECT_EQ(got.count(), want.count());
      EXPECT_TRUE(got == want) << "backend " << to_string(GetParam()) << " differs from gold";
    } else {
      const Occupancy near = near_mask_edge(rig, masks, grid, tol);
      EXPECT_EQ(count_differences_outside(got, want, near), 0)
          << "backend " << to_string(GetParam()) << " differs from gold away from mask edges";
    }
    return got;
  }

  void SetUp() override {
    CarveOptions o;
    o.grid = GridSpec::default_volume(8);
    o.backend = GetParam();
    auto c = Carver::create(o);
    if (!c.ok()) GTEST_SKIP() << "backend " << to_string(GetParam()) << ": " << c.error();
  }
};

TEST_P(CarveBackendTest, StandingPersonMatchesGold) {
  RingRigOptions ro;
  ro.width = 200;
  ro.height = 150;
  const Rig rig = ring_rig(ro);
  const auto masks = render_capsule_masks(rig, standing_person());
  const Occupancy hull = expect_matches_gold(rig, masks, GridSpec::default_volume(50));
  // A person fills a few percent of the volume: not empty, not everything.
  EXPECT_GT(hull.count(), 1000);
  EXPECT_LT(hull.count(), hull.spec().count() / 10);
}

TEST_P(CarveBackendTest, StandingPersonWithLensDistortionMatchesGold) {
  RingRigOptions ro;
  ro.width = 160;
  ro.height = 120;
  ro.k1 = -0.25;
  ro.k2 = 0.08;
  ro.p1 = 0.002;
  ro.p2 = -0.003;
  const Rig rig = ring_rig(ro);
  const auto masks = render_capsule_masks(rig, standing_person());
  const Occupancy hull = expect_matches_gold(rig, masks, GridSpec::default_volume(64));
  EXPECT_GT(hull.count(), 1000);
}

TEST_P(CarveBackendTest, RandomRigsAndMasksMatchGold) {
  std::mt19937 rng(1234);
  std::uniform_int_distribution<int> dim(5, 45);
  std::uniform_int_distribution<int> cams(1, 5);
  for (int trial = 0; trial < 12; ++trial) {
    SCOPED_TRACE("trial " + std::to_string(trial));
    const GridSpec grid =
        GridSpec::box({-0.3, -0.5, 0.1}, {0.4, 0.2, 0.9}, dim(rng), dim(rng), dim(rng));
    const Rig rig = random_rig(grid, rng, cams(rng));
    expect_matches_gold(rig, random_masks(rig, rng), grid);
  }
}

TEST_P(CarveBackendTest, FullMasksKeepEveryVoxelTheCamerasSee) {
  RingRigOptions ro;
  ro.width = 120;
  ro.height = 90;
  const Rig rig = ring_rig(ro);
  std::vector<cv::Mat> masks;
  for (const Camera& c : rig.cameras)
    masks.emplace_back(c.height, c.width, CV_8UC1, cv::Scalar(255));
  const Occupancy hull = expect_matches_gold(rig, masks, GridSpec::default_volume(40));
  EXPECT_GT(hull.count(), 0);
}

TEST_P(CarveBackendTest, EmptyMasksCarveEverything) {
  const Rig rig = ring_rig({});
  std::vector<cv::Mat> masks;
  for (const Camera& c : rig.cameras) masks.emplace_back(c.height, c.width, CV_8UC1, cv::Scalar(0));
  auto carver = make(GridSpec::default_volume(32));
  ASSERT_NE(carver, nullptr);
  Occupancy out;
  carver->carve(rig, masks, out);
  EXPECT_EQ(out.count(), 0);
  EXPECT_EQ(out.spec(), GridSpec::default_volume(32));
}

TEST_P(CarveBackendTest, CamerasThatDoNotSeeTheBoxCarveEverything) {
  Rig rig;
  // Looking away from the volume, and one beside it looking past it.
  rig.cameras.push_back(look_at_camera({0, -4, 1}, {0, -8, 1}, 160, 120, 150));
  rig.cameras.push_back(look_at_camera({4, 0, 1}, {4, 5, 1}, 160, 120, 150));
  std::vector<cv::Mat> masks;
  for (const Camera& c : rig.cameras)
    masks.emplace_back(c.height, c.width, CV_8UC1, cv::Scalar(255));
  const Occupancy hull = expect_matches_gold(rig, masks, GridSpec::default_volume(32));
  EXPECT_EQ(hull.count(), 0);
}

TEST_P(CarveBackendTest, CameraInsideTheBoxMatchesGold) {
  const GridSpec grid = GridSpec::default_volume(36);
  Rig rig;
  rig.cameras.push_back(look_at_camera({0.1, 0.05, 1.0}, {1, 0.3, 1.2}, 120, 90, 60));
  rig.cameras.push_back(look_at_camera({3, 0, 1.2}, {0, 0, 1}, 120, 90, 100));
  std::mt19937 rng(7);
  expect_matches_gold(rig, random_masks(rig, rng), grid);
}

TEST_P(CarveBackendTest, MaskCountMismatchIsAnError) {
  const Rig rig = ring_rig({});
  std::vector<cv::Mat> masks(3, cv::Mat(480, 640, CV_8UC1, cv::Scalar(255)));
  auto carver = make(GridSpec::default_volume(16));
  ASSERT_NE(carver, nullptr);
  Occupancy out;
  EXPECT_THROW(carver->carve(rig, masks, out), Error);
}

TEST_P(CarveBackendTest, MaskSizeOrTypeMismatchIsAnError) {
  const Rig rig = ring_rig({});
  auto carver = make(GridSpec::default_volume(16));
  ASSERT_NE(carver, nullptr);
  Occupancy out;
  std::vector<cv::Mat> masks(4, cv::Mat(480, 640, CV_8UC1, cv::Scalar(255)));
  masks[2] = cv::Mat(480, 320, CV_8UC1, cv::Scalar(255));
  try {
    carver->carve(rig, masks, out);
    ADD_FAILURE() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("mask 2"), std::string::npos) << e.what();
  }
  masks[2] = cv::Mat(480, 640, CV_32FC1, cv::Scalar(1));
  EXPECT_THROW(carver->carve(rig, masks, out), Error);
  EXPECT_THROW(carver->carve(Rig{}, {}, out), Error);
}

}  // namespace hullcap::testing
