// Performer body: ray / primitive intersection against a marched inside test,
// and the truth joints lying inside the body.
#include "actors/studio/body.hpp"

#include "runtime/core/error.hpp"

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include <random>

namespace hullcap {
namespace {

using Eigen::Vector3d;

// First point along the ray inside the primitive, by marching in 0.5 mm steps.
std::optional<double> march(const Primitive& p, const Vector3d& o, const Vector3d& d) {
  Body b;
  b.primitives = {p};
  for (double t = 0; t < 6.0; t += 0.0005) {
    if (inside_body(b, o + t * d)) return t;
  }
  return std::nullopt;
}

TEST(Body, RayIntersectionMatchesMarchedInsideTest) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Primitive> prims;
  Primitive cone;
  cone.cone = make_round_cone({0.1, -0.05, 1.0}, 0.09, {0.3, 0.2, 0.6}, 0.04);
  prims.push_back(cone);
  cone.cone = make_round_cone({0, 0, 1.0}, 0.05, {0, 0, 1.3}, 0.05);  // a capsule
  prims.push_back(cone);
  cone.cone =
      make_round_cone({0, 0, 1.0}, 0.03, {0.02, 0, 1.0}, 0.2);  // one sphere holds the other
  prims.push_back(cone);
  Primitive ell;
  ell.kind = Primitive::Kind::kEllipsoid;
  ell.ellipsoid.centre = {0.05, 0.0, 1.1};
  ell.ellipsoid.axes = Eigen::AngleAxisd(0.4, Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  ell.ellipsoid.radii = {0.2, 0.1, 0.3};
  prims.push_back(ell);
  int hits = 0, misses = 0;
  for (const Primitive& p : prims) {
    for (int i = 0; i < 300; ++i) {
      const Vector3d o(3 * u(rng), 3 * u(rng), 1.0 + 2 * u(rng));
      if (o.norm() < 1.0) continue;
      const Vector3d target(0.15 * u(rng), 0.15 * u(rng), 1.0 + 0.3 * u(rng));
      const Vector3d d = (target - o).normalized();
      const auto analytic = intersect(p, o, d);
      const auto marched = march(p, o, d);
      ASSERT_EQ(analytic.has_value(), marched.has_value()) << "ray " << i;
      if (!analytic) {
        ++misses;
        continue;
      }
      ++hits;
      EXPECT_NEAR(*analytic, *marched, 0.001) << "ray " << i;
      // The normal points back towards the camera side.
      EXPECT_LT(surface_normal(p, o + *analytic * d).dot(d), 0.0);
    }
  }
  EXPECT_GT(hits, 500);
  EXPECT_GT(misses, 20);
}

TEST(Body, TruthJointsAreInsideTheBody) {
  for (double yaw : {0.0, 1.0, 2.5}) {
    const BodyPose pose = standing_pose(1.75, 0.2, -0.3, yaw);
    for (double girth : {0.7, 1.0, 1.5}) {
      BodyOptions opt;
      opt.girth = girth;
      const Body body = build_body(pose, opt);
      EXPECT_NEAR(body.stature, 1.75, 0.1);
      for (int j = 0; j < kNumJoints; ++j) {
        EXPECT_TRUE(inside_body(body, pose.joints[static_cast<std::size_t>(j)]))
            << kJointNames[static_cast<std::size_t>(j)] << " girth " << girth;
      }
    }
  }
}

TEST(Body, FaceIsSkinAndBackOfHeadIsHair) {
  const BodyPose pose = standing_pose(1.75, 0, 0, M_PI / 2);  // facing +y
  const Body body = build_body(pose, BodyOptions{});
  const Vector3d head = body.head_centre;
  const auto front = cast_ray(body, head + Vector3d(0, 3, 0), Vector3d(0, -1, 0));
  const auto back = cast_ray(body, head + Vector3d(0, -3, 0), Vector3d(0, 1, 0));
  const auto top = cast_ray(body, head + Vector3d(0, 0, 3), Vector3d(0, 0, -1));
  ASSERT_TRUE(front && back && top);
  EXPECT_EQ(body.material_at(front->primitive, head + Vector3d(0, 3 - front->t, 0)),
            Material::kSkin);
  EXPECT_EQ(body.material_at(back->primitive, head + Vector3d(0, -3 + back->t, 0)),
            Material::kHair);
  EXPECT_EQ(body.material_at(top->primitive, head + Vector3d(0, 0, 3 - top->t)), Material::kHair);
}

TEST(Body, ShortSleevesBareTheForearms) {
  const BodyPose pose = standing_pose();
  BodyOptions opt;
  const auto count_skin = [&](const Body& b) {
    int n = 0;
    for (const auto& p : b.primitives) n += p.material == Material::kSkin;
    return n;
  };
  const int sleeves = count_skin(build_body(pose, opt));
  opt.short_sleeves = true;
  EXPECT_EQ(count_skin(build_body(pose, opt)), sleeves + 2);
}

TEST(Body, OptionsAreChecked) {
  BodyOptions opt;
  opt.girth = 3;
  EXPECT_THROW(opt.check(), Error);
  EXPECT_EQ(parse_skin_tone("dark"), SkinTone::kDark);
  EXPECT_THROW(parse_skin_tone("green"), Error);
  BodyPose bad = standing_pose();
  bad.joints[3].x() = std::nan("");
  EXPECT_THROW(build_body(bad, BodyOptions{}), Error);
}

TEST(Body, SkinAlbedosAreSkinColoured) {
  // Real skin pixels (UCI set) have R > G > B with G/R around 0.6 - 0.8.
  for (SkinTone t : {SkinTone::kLight, SkinTone::kMedium, SkinTone::kTan, SkinTone::kDark}) {
    const Eigen::Vector3f s = material_albedos(t)[0];
    EXPECT_GT(s.x(), s.y());
    EXPECT_GT(s.y(), s.z());
    EXPECT_GT(s.y() / s.x(), 0.55f);
    EXPECT_LT(s.y() / s.x(), 0.85f);
  }
}

TEST(Body, TrunkDoesNotHangBetweenTheThighsWhenTheRootIsLow) {
  // Skeletons put their root ("pelvis") joint where their author chose: the
  // Daz one lies 2.6 cm below the hip joints. The trunk is built from at
  // least 0.1 stature above the hips, so the crotch stays where the thighs
  // meet whatever the root.
  for (const double below : {-0.10, 0.026}) {  // root 10 cm above / 2.6 cm below the hips
    BodyPose pose = standing_pose(1.75);
    const Vector3d hl = pose.joints[static_cast<std::size_t>(Joint::kHipL)];
    const Vector3d hr = pose.joints[static_cast<std::size_t>(Joint::kHipR)];
    const Vector3d hip_c = 0.5 * (hl + hr);
    pose.joints[static_cast<std::size_t>(Joint::kPelvis)] = hip_c - Vector3d(0, 0, below);
    const Body body = build_body(pose, BodyOptions{});
    // Between the thighs, 12 cm below the hip joints: the gap between the legs.
    EXPECT_FALSE(inside_body(body, hip_c - Vector3d(0, 0, 0.12))) << "root " << below << " m below";
    // The abdomen still covers the hips.
    EXPECT_TRUE(inside_body(body, hip_c + Vector3d(0, 0, 0.02))) << "root " << below << " m below";
  }
}

}  // namespace
}  // namespace hullcap
