#include "actors/segmentation/segmenter.hpp"
#include "actors/segmentation/synthetic.hpp"
#include "runtime/core/error.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <string>

namespace hullcap {
namespace {

double iou(const cv::Mat& a, const cv::Mat& b) {
  const double inter = cv::countNonZero(a & b);
  const double uni = cv::countNonZero(a | b);
  return uni > 0 ? inter / uni : 1.0;
}

void expect_error_mentions(const std::function<void()>& f, const std::vector<std::string>& parts) {
  try {
    f();
    FAIL() << "expected hullcap::Error";
  } catch (const Error& e) {
    for (const auto& p : parts)
      EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what() << " lacks " << p;
  }
}

TEST(Segmenter, FindsPersonRejectsShadowAndSpecks) {
  SyntheticOptions so;
  so.noise = 3.0;
  const SyntheticScene s = make_synthetic_scene(so);
  SegmentationOptions o;
  Segmenter seg(o, {s.background}, "cam0");
  cv::Mat sil, skin;
  SegmentStats st;
  seg.segment(s.frame, sil, skin, &st);
  EXPECT_GT(iou(sil, s.silhouette), 0.97);
  EXPECT_EQ(cv::countNonZero(sil & s.shadow & ~s.silhouette), 0);  // shadow rejected
  EXPECT_GT(st.components, 1);                                     // the specks were seen...
  EXPECT_EQ(st.kept, 1);                                           // ...and dropped
  EXPECT_FALSE(st.empty);
  EXPECT_FALSE(st.covered);
  // Skin (shipped table): face and hands found, nothing outside the silhouette.
  EXPECT_EQ(cv::countNonZero(skin & ~sil), 0);
  EXPECT_GT(iou(skin, s.skin), 0.9);
  EXPECT_EQ(st.skin_pixels, cv::countNonZero(skin));
  EXPECT_EQ(st.silhouette_pixels, cv::countNonZero(sil));
}

TEST(Segmenter, NoAllocationPerFrame) {
  const SyntheticScene s = make_synthetic_scene({});
  Segmenter seg({}, {s.background});
  cv::Mat sil, skin;
  seg.segment(s.frame, sil, skin, nullptr);
  const uchar* p1 = sil.data;
  const uchar* p2 = skin.data;
  SyntheticOptions moved;
  moved.offset = 0.1;
  moved.seed = 5;
  const SyntheticScene s2 = make_synthetic_scene(moved);
  for (int i = 0; i < 3; ++i) {
    seg.segment(i % 2 == 0 ? s2.frame : s.frame, sil, skin, nullptr);
    EXPECT_EQ(sil.data, p1);
    EXPECT_EQ(skin.data, p2);
  }
}

TEST(Segmenter, EmptyFrameIsFlaggedNotFailed) {
  SyntheticOptions so;
  so.specks = 0;
  const SyntheticScene s = make_synthetic_scene(so);
  Segmenter seg({}, {s.background});
  cv::Mat sil, skin;
  SegmentStats st;
  seg.segment(s.background, sil, skin, &st);
  EXPECT_TRUE(st.empty);
  EXPECT_FALSE(st.covered);
  EXPECT_EQ(cv::countNonZero(sil), 0);
  EXPECT_EQ(cv::countNonZero(skin), 0);
}

TEST(Segmenter, CoveredCameraIsFlagged) {
  const SyntheticScene s = make_synthetic_scene({});
  const cv::Mat covered(s.frame.size(), CV_8UC3, cv::Scalar(10, 200, 10));
  SegmentationOptions o;
  Segmenter seg(o, {s.background});
  cv::Mat sil, skin;
  SegmentStats st;
  seg.segment(covered, sil, skin, &st);
  EXPECT_TRUE(st.covered);
  EXPECT_FALSE(st.empty);
  EXPECT_EQ(cv::countNonZero(sil), sil.total());  // carves nothing away
  EXPECT_EQ(cv::countNonZero(skin), 0);
  o.covered_as_full = false;
  Segmenter seg2(o, {s.background});
  seg2.segment(covered, sil, skin, &st);
  EXPECT_TRUE(st.covered);
  EXPECT_TRUE(st.empty);
  EXPECT_EQ(cv::countNonZero(sil), 0);
}

TEST(Segmenter, WrongFrameSizeNamesCameraAndSizes) {
  const SyntheticScene s = make_synthetic_scene({});
  Segmenter seg({}, {s.background}, "cam2");
  cv::Mat small(240, 320, CV_8UC3, cv::Scalar(0, 0, 0));
  cv::Mat sil, skin;
  expect_error_mentions([&] { seg.segment(small, sil, skin, nullptr); },
                        {"cam2", "320x240", "640x480"});
  cv::Mat grey(480, 640, CV_8UC1, cv::Scalar(0));
  EXPECT_THROW(seg.segment(grey, sil, skin, nullptr), Error);
}

Rig rig_of(int n, int w, int h) {
  Rig rig;
  for (int i = 0; i < n; ++i) {
    Camera c;
    c.name = "cam" + std::to_string(i);
    c.width = w;
    c.height = h;
    rig.cameras.push_back(c);
  }
  return rig;
}

TEST(MaskSetSegmenter, WrongBackgroundCountOrSizeIsAnError) {
  SyntheticOptions so;
  so.width = 160;
  so.height = 120;
  const SyntheticScene s = make_synthetic_scene(so);
  const Rig rig = rig_of(3, 160, 120);
  expect_error_mentions(
      [&] {
        MaskSetSegmenter({}, {{s.background}, {s.background}}, &rig);
      },
      {"3 cameras", "2"});
  const Rig wrong = rig_of(2, 320, 240);
  expect_error_mentions(
      [&] {
        MaskSetSegmenter({}, {{s.background}, {s.background}}, &wrong);
      },
      {"cam0", "160x120", "320x240"});
  expect_error_mentions(
      [&] {
        MaskSetSegmenter({}, {{s.background}, {}}, nullptr);
      },
      {"camera 1", "no background"});
}

TEST(MaskSetSegmenter, SegmentsAllCamerasInParallel) {
  std::vector<SyntheticScene> scenes;
  std::vector<std::vector<cv::Mat>> bgs;
  std::vector<cv::Mat> frames;
  for (int i = 0; i < 4; ++i) {
    SyntheticOptions so;
    so.width = 320;
    so.height = 240;
    so.seed = 10 + i;
    so.offset = 0.05 * (i - 2);
    scenes.push_back(make_synthetic_scene(so));
    bgs.push_back({scenes.back().background});
    frames.push_back(scenes.back().frame);
  }
  frames[2] = scenes[2].background;  // the person is out of this view
  const Rig rig = rig_of(4, 320, 240);
  MaskSetSegmenter seg({}, bgs, &rig);
  MaskSet out;
  seg.segment(frames, out);
  ASSERT_EQ(out.silhouettes.size(), 4U);
  EXPECT_EQ(out.empty_count(), 1);
  EXPECT_EQ(out.covered_count(), 0);
  for (int i : {0, 1, 3}) EXPECT_GT(iou(out.silhouettes[i], scenes[i].silhouette), 0.95) << i;
  const uchar* p = out.silhouettes[0].data;
  seg.segment(frames, out);
  EXPECT_EQ(out.silhouettes[0].data, p);
  EXPECT_THROW(seg.segment({frames[0]}, out), Error);
}

TEST(SegmentationOptions, CheckNamesTheField) {
  SegmentationOptions o;
  o.adaptation_rate = 1.5;
  expect_error_mentions([&] { o.check(); }, {"adaptation_rate"});
  o = {};
  o.covered_fraction = 0;
  expect_error_mentions([&] { o.check(); }, {"covered_fraction"});
  o = {};
  o.cleanup.morphology_radius = 99;
  expect_error_mentions([&] { o.check(); }, {"morphology_radius"});
  o = {};
  o.skin_table = "/nonexistent/table.bin";
  const SyntheticScene s = make_synthetic_scene({});
  expect_error_mentions([&] { Segmenter seg(o, {s.background}); }, {"/nonexistent/table.bin"});
}

}  // namespace
}  // namespace hullcap
