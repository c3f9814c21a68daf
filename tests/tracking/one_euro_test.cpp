#include "actors/tracking/one_euro.hpp"

#include "runtime/core/error.hpp"

#include <gtest/gtest.h>

#include <random>

namespace hullcap {
namespace {

TEST(OneEuroFilter, SmoothsJitterAtRest) {
  OneEuroFilter f;
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0, 0.01);
  double raw_var = 0;
  double out_var = 0;
  for (int i = 0; i < 300; ++i) {
    Joints15 j;
    for (auto& p : j) p = Eigen::Vector3d(noise(rng), noise(rng), 1 + noise(rng));
    const Joints15 o = f.apply(j, 1.0 / 30);
    if (i < 30) continue;
    raw_var += (j[0] - Eigen::Vector3d(0, 0, 1)).squaredNorm();
    out_var += (o[0] - Eigen::Vector3d(0, 0, 1)).squaredNorm();
  }
  EXPECT_LT(out_var, 0.3 * raw_var);
}

TEST(OneEuroFilter, FollowsFastMotionWithSmallLag) {
  OneEuroOptions o;
  o.beta = 5;
  OneEuroFilter f(o);
  Joints15 j = zero_joints();
  Joints15 out = zero_joints();
  for (int i = 0; i < 60; ++i) {
    for (auto& p : j) p = Eigen::Vector3d(2.0 * i / 30, 0, 0);  // 2 m/s
    out = f.apply(j, 1.0 / 30);
  }
  EXPECT_LT((out[0] - j[0]).norm(), 0.05);
}

TEST(OneEuroOptions, CheckNamesTheField) {
  OneEuroOptions o;
  o.min_cutoff = 0;
  try {
    o.check();
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("min_cutoff"), std::string::npos);
  }
}

}  // namespace
}  // namespace hullcap
