// Studio renderer: truth joints inside the silhouettes, determinism, noise,
// background, skin masks, shadows, and the studio source.
#include "actors/studio/renderer.hpp"

#include "actors/studio/rig.hpp"
#include "actors/studio/studio_source.hpp"

#include "runtime/core/error.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

namespace hullcap {
namespace {

using Eigen::Vector3d;

Rig test_rig(int cameras = 4, int w = 320, int h = 240) {
  RigOptions o;
  o.cameras = cameras;
  o.width = w;
  o.height = h;
  return make_rig(o);
}

struct Frame {
  std::vector<cv::Mat> bgr, sil, skin;
};

Frame render(const Renderer& r, const BodyPose& pose, std::uint64_t frame = 0) {
  const int n = r.rig().size();
  Frame f;
  f.bgr.resize(static_cast<std::size_t>(n));
  f.sil.resize(static_cast<std::size_t>(n));
  f.skin.resize(static_cast<std::size_t>(n));
  std::vector<CameraTargets> t(static_cast<std::size_t>(n));
  for (std::size_t c = 0; c < t.size(); ++c) t[c] = {&f.bgr[c], &f.sil[c], &f.skin[c]};
  r.render_all(r.prepare(pose), frame, t);
  return f;
}

// An arm raised above the head and a leg stepping forward: limbs away from the trunk.
BodyPose reaching_pose() {
  BodyPose p = standing_pose(1.8, 0.3, -0.2, 0.7);
  const Vector3d up(0, 0, 1);
  auto& j = p.joints;
  const Vector3d sl = j[idx(Joint::kShoulderL)];
  j[idx(Joint::kElbowL)] = sl + 0.28 * Vector3d(0.2, 0.3, 0.93).normalized();
  p.wrist_l = j[idx(Joint::kElbowL)] + 0.26 * up;
  j[idx(Joint::kHandL)] = p.wrist_l + 0.09 * up;
  p.finger_l = p.wrist_l + 0.18 * up;
  j[idx(Joint::kKneeR)] += Vector3d(0.2, 0.1, 0.05);
  j[idx(Joint::kFootR)] += Vector3d(0.3, 0.1, 0.1);
  p.toe_r = j[idx(Joint::kFootR)] + Vector3d(0.15, 0.05, -0.05);
  return p;
}

TEST(StudioRenderer, TruthJointsLandInsideTheSilhouetteInEveryCamera) {
  RenderOptions opt;
  opt.noise = 0;
  const Renderer r(test_rig(6), opt);
  for (const BodyPose& pose :
       {standing_pose(), standing_pose(1.6, -0.5, 0.4, 2.0), reaching_pose()}) {
    const Frame f = render(r, pose);
    for (int c = 0; c < r.rig().size(); ++c) {
      const Camera& cam = r.rig().cameras[static_cast<std::size_t>(c)];
      // Every joint lies inside a solid primitive, so the pixel it projects to
      // shows the body whatever stands in front: no occlusion excuse. One
      // pixel of tolerance covers the pixel-centre sampling.
      cv::Mat sil;
      cv::dilate(f.sil[static_cast<std::size_t>(c)], sil, cv::Mat::ones(3, 3, CV_8U));
      EXPECT_GT(cv::countNonZero(f.sil[static_cast<std::size_t>(c)]), 500);
      for (int j = 0; j < kNumJoints; ++j) {
        const auto p = cam.project(pose.joints[static_cast<std::size_t>(j)]);
        ASSERT_TRUE(p);
        const int x = static_cast<int>(std::lround(p->x())),
                  y = static_cast<int>(std::lround(p->y()));
        ASSERT_TRUE(x >= 0 && y >= 0 && x < cam.width && y < cam.height);
        EXPECT_EQ(sil.at<unsigned char>(y, x), 255)
            << kJointNames[static_cast<std::size_t>(j)] << " in " << cam.name;
      }
    }
  }
}

TEST(StudioRenderer, SilhouetteIsExactlyWhereRaysHitTheBody) {
  RenderOptions opt;
  opt.noise = 0;
  const Renderer r(test_rig(3), opt);
  const BodyPose pose = reaching_pose();
  const Frame f = render(r, pose);
  const Body body = build_body(pose, opt.body);
  const Camera& cam = r.rig().cameras[1];
  int checked = 0;
  for (int y = 0; y < cam.height; y += 3) {
    for (int x = 0; x < cam.width; x += 3) {
      const bool hit = cast_ray(body, cam.centre(), cam.ray({x, y})).has_value();
      ASSERT_EQ(hit, f.sil[1].at<unsigned char>(y, x) == 255) << x << "," << y;
      ++checked;
    }
  }
  EXPECT_GT(checked, 8000);
}

TEST(StudioRenderer, SameSeedGivesIdenticalImages) {
  RenderOptions opt;
  opt.noise = 3;
  opt.seed = 42;
  const Renderer a(test_rig(), opt), b(test_rig(), opt);
  const Frame fa = render(a, reaching_pose(), 5), fb = render(b, reaching_pose(), 5);
  for (std::size_t c = 0; c < fa.bgr.size(); ++c) {
    EXPECT_EQ(cv::norm(fa.bgr[c], fb.bgr[c], cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(fa.sil[c], fb.sil[c], cv::NORM_INF), 0.0);
  }
  // Rendering again into the same buffers changes nothing either.
  const Frame again = render(a, reaching_pose(), 5);
  EXPECT_EQ(cv::norm(fa.bgr[2], again.bgr[2], cv::NORM_INF), 0.0);
}

TEST(StudioRenderer, DifferentSeedsAndFramesGiveDifferentNoise) {
  RenderOptions opt;
  opt.noise = 3;
  const Renderer a(test_rig(), opt);
  opt.seed = 2;
  const Renderer b(test_rig(), opt);
  const Frame f0 = render(a, standing_pose(), 0), f1 = render(a, standing_pose(), 1);
  const Frame g0 = render(b, standing_pose(), 0);
  EXPECT_GT(cv::norm(f0.bgr[0], f1.bgr[0], cv::NORM_L1), 0.0);
  EXPECT_GT(cv::norm(f0.bgr[0], g0.bgr[0], cv::NORM_L1), 0.0);
  // The silhouette does not depend on the noise.
  EXPECT_EQ(cv::norm(f0.sil[0], g0.sil[0], cv::NORM_INF), 0.0);
  // The noise has the requested spread: frame minus clean background, off the body.
  cv::Mat diff;
  a.clean_background(0).convertTo(diff, CV_32FC3);
  cv::Mat noisy;
  a.render_background(0, 3, noisy);
  noisy.convertTo(noisy, CV_32FC3);
  cv::Scalar mean, stddev;
  cv::meanStdDev(noisy - diff, mean, stddev);
  EXPECT_NEAR(stddev[0], 3.0, 0.3);
  EXPECT_NEAR(mean[1], 0.0, 0.2);
}

TEST(StudioRenderer, BackgroundIsIdenticalBetweenFramesWithoutNoise) {
  RenderOptions opt;
  opt.noise = 0;
  const Renderer r(test_rig(), opt);
  cv::Mat a, b;
  r.render_background(1, 0, a);
  r.render_background(1, 77, b);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(a, r.clean_background(1), cv::NORM_INF), 0.0);
  // Away from the performer and its shadow, a frame equals the background.
  const Frame f = render(r, standing_pose(), 3);
  cv::Mat near_body;
  cv::dilate(f.sil[1], near_body, cv::Mat::ones(61, 61, CV_8U));
  cv::Mat diff;
  cv::absdiff(f.bgr[1], a, diff);
  diff.setTo(cv::Scalar::all(0), near_body);
  EXPECT_EQ(cv::norm(diff, cv::NORM_INF), 0.0);
  // The room is textured, not flat.
  cv::Scalar mean, stddev;
  cv::meanStdDev(a, mean, stddev);
  EXPECT_GT(stddev[1], 10.0);
}

TEST(StudioRenderer, SkinOnFaceAndHandsNotOnTheBackOfTheHead) {
  RenderOptions opt;
  opt.noise = 0;
  RigOptions ro;
  ro.cameras = 4;
  ro.width = 640;
  ro.height = 480;
  ro.jitter = 0;
  const Renderer r(make_rig(ro), opt);
  // cam0 is on +x looking back at the origin, cam2 on -x.
  const BodyPose facing_cam0 = standing_pose(1.75, 0, 0, 0);
  const Frame f = render(r, facing_cam0);
  const Body body = build_body(facing_cam0, opt.body);
  const auto head_box = [&](int c) {
    const Camera& cam = r.rig().cameras[static_cast<std::size_t>(c)];
    cv::Rect box;
    const Primitive& head = body.primitives[0];
    std::vector<cv::Point> pts;
    for (int i = 0; i < 8; ++i) {
      const Vector3d corner((i & 1) ? head.box_max.x() : head.box_min.x(),
                            (i & 2) ? head.box_max.y() : head.box_min.y(),
                            (i & 4) ? head.box_max.z() : head.box_min.z());
      const auto p = cam.project(corner);
      pts.emplace_back(static_cast<int>(p->x()), static_cast<int>(p->y()));
    }
    return cv::boundingRect(pts) & cv::Rect(0, 0, cam.width, cam.height);
  };
  const int face_front = cv::countNonZero(f.skin[0](head_box(0)));
  const int face_back = cv::countNonZero(f.skin[2](head_box(2)));
  EXPECT_GT(face_front, 150);
  EXPECT_EQ(face_back, 0);
  // Hands are skin from every side.
  for (int c = 0; c < 4; ++c) {
    const Camera& cam = r.rig().cameras[static_cast<std::size_t>(c)];
    const auto hand = cam.project(facing_cam0.joints[idx(Joint::kHandL)]);
    const auto hand_r = cam.project(facing_cam0.joints[idx(Joint::kHandR)]);
    const cv::Rect around_l(static_cast<int>(hand->x()) - 6, static_cast<int>(hand->y()) - 6, 13,
                            13);
    const cv::Rect around_r(static_cast<int>(hand_r->x()) - 6, static_cast<int>(hand_r->y()) - 6,
                            13, 13);
    EXPECT_GT(cv::countNonZero(f.skin[static_cast<std::size_t>(c)](around_l)) +
                  cv::countNonZero(f.skin[static_cast<std::size_t>(c)](around_r)),
              20)
        << cam.name;
  }
  // Skin pixels look like skin: R > G > B, and the skin mask is inside the silhouette.
  cv::Mat outside;
  cv::bitwise_and(f.skin[0], ~f.sil[0], outside);
  EXPECT_EQ(cv::countNonZero(outside), 0);
  const cv::Scalar skin_mean = cv::mean(f.bgr[0], f.skin[0]);
  EXPECT_GT(skin_mean[2], skin_mean[1]);
  EXPECT_GT(skin_mean[1], skin_mean[0]);
}

TEST(StudioRenderer, FloorShadowDarkensTheFloorNearTheFeet) {
  RenderOptions opt;
  opt.noise = 0;
  const Renderer r(test_rig(4, 640, 480), opt);
  const BodyPose pose = standing_pose();
  const Frame f = render(r, pose);
  int darker = 0, seen = 0;
  for (int c = 0; c < 4; ++c) {
    const Camera& cam = r.rig().cameras[static_cast<std::size_t>(c)];
    // Floor points around each ankle, just outside the shoe.
    for (Joint foot : {Joint::kFootL, Joint::kFootR}) {
      for (int k = 0; k < 8; ++k) {
        const double a = k * M_PI / 4;
        const Vector3d q =
            pose.joints[idx(foot)] + Vector3d(0.09 * std::cos(a), 0.09 * std::sin(a), 0);
        const auto p = cam.project({q.x(), q.y(), 0.0});
        const int x = static_cast<int>(std::lround(p->x())),
                  y = static_cast<int>(std::lround(p->y()));
        if (f.sil[static_cast<std::size_t>(c)].at<unsigned char>(y, x)) continue;
        ++seen;
        const cv::Vec3b lit = r.clean_background(c).at<cv::Vec3b>(y, x);
        const cv::Vec3b shaded = f.bgr[static_cast<std::size_t>(c)].at<cv::Vec3b>(y, x);
        darker += shaded[1] < 0.85 * lit[1];
      }
    }
  }
  EXPECT_GT(seen, 20);
  EXPECT_GT(darker, seen * 3 / 4);
}

TEST(StudioSource, RendersIntoGivenBuffersAndGivesTheTruth) {
  std::vector<BodyPose> poses = {standing_pose(), reaching_pose(), standing_pose(1.7, 1.5, 0, 0)};
  StudioOptions opt;
  opt.render.noise = 1;
  const StudioSource source(poses, 25.0, test_rig(3), opt);
  EXPECT_EQ(source.frames(), 3);
  EXPECT_EQ(source.cameras(), 3);
  std::vector<cv::Mat> images(3), sils(3), skins(3);
  for (auto& m : images) m.create(240, 320, CV_8UC3);
  const unsigned char* before = images[1].data;
  source.render(1, images, sils, skins);
  EXPECT_EQ(images[1].data, before);  // written in place
  EXPECT_GT(cv::countNonZero(sils[1]), 500);
  const TruthRecord t = source.truth(1);
  EXPECT_EQ(t.frame, 1);
  EXPECT_DOUBLE_EQ(t.t, 1 / 25.0);
  EXPECT_TRUE(t.in_volume);
  for (int j = 0; j < kNumJoints; ++j)
    EXPECT_EQ(t.joints[static_cast<std::size_t>(j)], poses[1].joints[static_cast<std::size_t>(j)]);
  EXPECT_FALSE(source.truth(2).in_volume);  // x = 1.5 m is outside the 2 m box
  // Without mask buffers.
  source.render(0, images);
  cv::Mat bg;
  source.render_background(0, bg);
  EXPECT_EQ(bg.size(), cv::Size(320, 240));
}

TEST(StudioSource, JpegRoundTripAddsMildArtefactsInPlace) {
  StudioOptions opt;
  opt.render.noise = 0;
  const StudioSource clean({standing_pose()}, 30.0, test_rig(3), opt);
  opt.jpeg_quality = 90;
  const StudioSource mjpeg({standing_pose()}, 30.0, test_rig(3), opt);
  std::vector<cv::Mat> a(3), b(3);
  for (auto& m : b) m.create(240, 320, CV_8UC3);
  const unsigned char* before = b[0].data;
  clean.render(0, a);
  mjpeg.render(0, b);
  EXPECT_EQ(b[0].data, before);
  const double mean_abs = cv::norm(a[0], b[0], cv::NORM_L1) / static_cast<double>(a[0].total() * 3);
  EXPECT_GT(mean_abs, 0.1);
  EXPECT_LT(mean_abs, 4.0);
  opt.jpeg_quality = 101;
  EXPECT_THROW(opt.check(), Error);
}

}  // namespace
}  // namespace hullcap
