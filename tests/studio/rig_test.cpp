// Studio rig: every camera sees the whole capture volume; rig.yaml round trip.
#include "actors/studio/rig.hpp"

#include "runtime/core/error.hpp"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include <cmath>
#include <filesystem>

namespace hullcap {
namespace {

TEST(StudioRig, EveryCameraSeesTheWholeVolume) {
  for (int n : {3, 4, 8, 16}) {
    for (auto [w, h] : {std::pair{320, 240}, std::pair{640, 480}, std::pair{1280, 720}}) {
      RigOptions o;
      o.cameras = n;
      o.width = w;
      o.height = h;
      o.seed = static_cast<std::uint64_t>(n * 31 + w);
      const Rig rig = make_rig(o);
      ASSERT_EQ(rig.size(), n);
      for (const Camera& c : rig.cameras) {
        EXPECT_TRUE(volume_visible(c, GridSpec::default_volume(8), 1.0)) << c.name << " " << w;
        EXPECT_EQ(c.width, w);
        // A webcam-like field of view and mild barrel distortion.
        const double hfov = 2 * std::atan(0.5 * w / c.K(0, 0)) * 180 / M_PI;
        EXPECT_GT(hfov, 55);
        EXPECT_LT(hfov, 95);
        EXPECT_LT(c.dist[0], -0.03);
        EXPECT_GT(c.dist[0], -0.15);
        // Looking at the volume centre: (0, 0, 1) near the image centre.
        const auto p = c.project({0, 0, 1});
        ASSERT_TRUE(p);
        EXPECT_NEAR(p->x(), w / 2.0, 0.1 * w);
        EXPECT_NEAR(p->y(), h / 2.0, 0.1 * h);
        EXPECT_GT(c.centre().z(), 1.7);
        EXPECT_LT(c.centre().z(), 2.3);
      }
    }
  }
}

TEST(StudioRig, SeedVariesTheCamerasAndIsDeterministic) {
  RigOptions o;
  const Rig a = make_rig(o), b = make_rig(o);
  o.seed = 2;
  const Rig c = make_rig(o);
  EXPECT_TRUE(a.cameras[1].K.isApprox(b.cameras[1].K));
  EXPECT_TRUE(a.cameras[1].t.isApprox(b.cameras[1].t));
  EXPECT_FALSE(a.cameras[1].t.isApprox(c.cameras[1].t));
}

TEST(StudioRig, YawTurnsTheWholeRing) {
  // cam0 on the +x axis, turned by yaw_deg counter-clockwise; the others
  // keep their spacing, and every camera still sees the whole volume.
  RigOptions o;
  o.jitter = 0;
  o.yaw_deg = 45;
  const Rig rig = make_rig(o);
  for (int i = 0; i < rig.size(); ++i) {
    const Camera& c = rig.cameras[static_cast<std::size_t>(i)];
    const Eigen::Vector3d centre = -c.R.transpose() * c.t;
    const double want = (45.0 + 90.0 * i) * M_PI / 180.0;
    EXPECT_NEAR(std::atan2(centre.y(), centre.x()), std::remainder(want, 2 * M_PI), 1e-9) << i;
    EXPECT_TRUE(volume_visible(c, o.volume, o.margin_px)) << i;
  }
  o.yaw_deg = 400;
  EXPECT_THROW(make_rig(o), Error);
}

TEST(StudioRig, RoundTripsThroughRigYaml) {
  const Rig rig = make_rig(RigOptions{});
  const auto file = std::filesystem::temp_directory_path() / "hullcap_studio_rig_test.yaml";
  write_rig(rig, file);
  // Plain OpenCV reads it too.
  cv::FileStorage fs(file.string(), cv::FileStorage::READ);
  ASSERT_TRUE(fs.isOpened());
  EXPECT_EQ(static_cast<int>(fs["cameras"].size()), rig.size());
  cv::Mat K;
  fs["cameras"][2]["K"] >> K;
  EXPECT_NEAR(K.at<double>(0, 0), rig.cameras[2].K(0, 0), 1e-9);
  const Rig back = read_rig(file);
  ASSERT_EQ(back.size(), rig.size());
  for (int i = 0; i < rig.size(); ++i) {
    const Camera& a = rig.cameras[static_cast<std::size_t>(i)];
    const Camera& b = back.cameras[static_cast<std::size_t>(i)];
    EXPECT_EQ(a.name, b.name);
    EXPECT_TRUE(a.K.isApprox(b.K, 1e-12));
    EXPECT_TRUE(a.R.isApprox(b.R, 1e-12));
    EXPECT_TRUE(a.t.isApprox(b.t, 1e-12));
    for (int k = 0; k < 5; ++k)
      EXPECT_DOUBLE_EQ(a.dist[static_cast<std::size_t>(k)], b.dist[static_cast<std::size_t>(k)]);
  }
}

TEST(StudioRig, OptionsAreChecked) {
  RigOptions o;
  o.cameras = 2;
  EXPECT_THROW(make_rig(o), Error);
  o = RigOptions{};
  o.width = 2000;
  EXPECT_THROW(make_rig(o), Error);
}

}  // namespace
}  // namespace hullcap
