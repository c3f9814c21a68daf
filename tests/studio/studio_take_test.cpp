// End to end at library level: the built-in clip through the studio into a
// take folder, read back, with the truth inside the stored silhouettes.
#include "actors/studio/rig.hpp"
#include "actors/studio/studio_source.hpp"
#include "runtime/motion/motion.hpp"
#include "runtime/take/take.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <filesystem>

namespace hullcap {
namespace {

TEST(StudioTake, BuiltInClipRoundTripsThroughATakeFolder) {
  MotionOptions mo;
  mo.fps = 30;
  mo.frames = 8;
  mo.warmup_s = 0.1;
  const MotionClip clip = load_motion(mo);
  ASSERT_EQ(clip.frames.size(), 8u);
  RigOptions ro;
  ro.cameras = 3;
  ro.width = 320;
  ro.height = 240;
  StudioOptions so;
  so.render.noise = 2;
  const StudioSource source(clip, make_rig(ro), so);

  const auto dir = std::filesystem::temp_directory_path() / "hullcap_studio_take_test";
  std::filesystem::remove_all(dir);
  TakeInfo info;
  info.fps = clip.fps;
  info.frames = source.frames();
  info.width = 320;
  info.height = 240;
  info.masks = true;
  info.truth = true;
  info.source = clip.source;
  info.transform = clip.transform;
  {
    TakeWriter writer(dir, info, source.rig());
    std::vector<cv::Mat> images(3), sils(3), skins(3);
    for (int c = 0; c < 3; ++c) {
      cv::Mat bg;
      source.render_background(c, bg);
      writer.write_background(c, bg);
    }
    for (int f = 0; f < source.frames(); ++f) {
      source.render(f, images, sils, skins);
      for (int c = 0; c < 3; ++c) {
        const auto i = static_cast<std::size_t>(c);
        writer.write_frame(f, c, images[i]);
        writer.write_masks(f, c, sils[i], skins[i]);
      }
      writer.write_truth(source.truth(f));
    }
    writer.finish(source.frames());
  }

  const TakeReader reader(dir);
  EXPECT_EQ(reader.frames(), 8);
  EXPECT_FALSE(reader.info().transform.is_null());
  const auto truth = reader.read_truth();
  ASSERT_EQ(truth.size(), 8u);
  for (int f = 0; f < 8; f += 7) {
    for (int c = 0; c < 3; ++c) {
      cv::Mat sil, skin;
      reader.read_masks(f, c, sil, skin);
      cv::dilate(sil, sil, cv::Mat::ones(3, 3, CV_8U));
      const Camera& cam = reader.rig().cameras[static_cast<std::size_t>(c)];
      for (int j = 0; j < kNumJoints; ++j) {
        const auto p =
            cam.project(truth[static_cast<std::size_t>(f)].joints[static_cast<std::size_t>(j)]);
        ASSERT_TRUE(p);
        const int x = static_cast<int>(std::lround(p->x())),
                  y = static_cast<int>(std::lround(p->y()));
        ASSERT_TRUE(x >= 0 && y >= 0 && x < cam.width && y < cam.height)
            << kJointNames[static_cast<std::size_t>(j)];
        EXPECT_EQ(sil.at<unsigned char>(y, x), 255)
            << "frame " << f << " " << kJointNames[static_cast<std::size_t>(j)] << " in "
            << cam.name;
      }
      // The decoded JPEG frame differs from the background where the performer is.
      cv::Mat diff;
      cv::absdiff(reader.read_frame(f, c), reader.read_background(c), diff);
      EXPECT_GT(cv::mean(diff, sil)[1], 10.0);
    }
  }
}

}  // namespace
}  // namespace hullcap
