#include "actors/segmentation/background_model.hpp"
#include "actors/segmentation/synthetic.hpp"
#include "runtime/core/error.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

namespace hullcap {
namespace {

cv::Mat solid(cv::Vec3b c, int w = 64, int h = 48) { return cv::Mat(h, w, CV_8UC3, c); }

int classify_count(const BackgroundModel& m, const cv::Mat& img) {
  cv::Mat out(img.size(), CV_8UC1);
  return m.classify(img, out);
}

TEST(BackgroundModel, ShadowOfSameChromaIsBackground) {
  const cv::Mat bg = solid({100, 140, 180});
  const BackgroundModel m({bg}, {});
  EXPECT_EQ(classify_count(m, bg), 0);
  EXPECT_EQ(classify_count(m, solid({60, 84, 108})), 0);    // 60 % brightness, same chroma
  EXPECT_EQ(classify_count(m, solid({110, 154, 198})), 0);  // 10 % brighter (highlight)
  // Much darker than shadow_min_brightness: foreground even with the same chroma.
  EXPECT_EQ(classify_count(m, solid({25, 35, 45})), 64 * 48);
}

TEST(BackgroundModel, ColouredPersonIsForeground) {
  const BackgroundModel m({solid({100, 140, 180})}, {});
  EXPECT_EQ(classify_count(m, solid({170, 90, 40})), 64 * 48);    // blue shirt
  EXPECT_EQ(classify_count(m, solid({100, 160, 160})), 64 * 48);  // a mild hue change
}

TEST(BackgroundModel, NoiseIsNotForeground) {
  SyntheticOptions o;
  o.noise = 3.0;
  o.specks = 0;
  const SyntheticScene s = make_synthetic_scene(o);
  BackgroundOptions bo;
  bo.noise_floor = 3.0;
  const BackgroundModel m({s.background}, bo);
  // A second noisy empty view: almost nothing may be foreground.
  SyntheticOptions o2 = o;
  o2.seed = 99;
  const SyntheticScene empty = make_synthetic_scene(o2);
  const int fg = classify_count(m, empty.background);
  EXPECT_LT(fg, 0.002 * o.width * o.height) << fg;
}

TEST(BackgroundModel, ManyFramesLearnSpreadPerPixel) {
  cv::RNG rng(3);
  std::vector<cv::Mat> frames;
  for (int i = 0; i < 8; ++i) {
    cv::Mat f = solid({100, 100, 100});
    cv::Mat n(f.size(), CV_16SC3);
    // Left half flickers by +-20 levels, right half is steady.
    rng.fill(n, cv::RNG::UNIFORM, cv::Scalar::all(-20), cv::Scalar::all(21));
    n.colRange(32, 64).setTo(cv::Scalar::all(0));
    cv::Mat g;
    f.convertTo(g, CV_16SC3);
    g += n;
    g.convertTo(f, CV_8UC3);
    frames.push_back(f);
  }
  const BackgroundModel m(frames, {});
  EXPECT_EQ(m.frames_learned(), 8);
  EXPECT_GT(m.spread().at<float>(10, 5), 8.0f);
  EXPECT_LT(m.spread().at<float>(10, 50), 4.0f);
}

TEST(BackgroundModel, BlackBackgroundStillSeesAPerson) {
  const BackgroundModel m({solid({0, 0, 0})}, {});
  EXPECT_EQ(classify_count(m, solid({40, 60, 120})), 64 * 48);
  EXPECT_EQ(classify_count(m, solid({2, 1, 3})), 0);
}

TEST(BackgroundModel, FastPathGivesTheSameMaskAsTheFullTest) {
  for (const double noise : {0.0, 2.0, 6.0})
    for (const double threshold : {2.0, 4.5, 9.0}) {
      SyntheticOptions so;
      so.noise = noise;
      so.width = 333;  // not a multiple of the 32-pixel block
      so.height = 97;
      so.seed = static_cast<std::uint32_t>(noise * 10 + threshold);
      const SyntheticScene s = make_synthetic_scene(so);
      BackgroundOptions bo;
      bo.chroma_threshold = threshold;
      bo.brightness_threshold = threshold * 0.8;
      const BackgroundModel m({s.background}, bo);
      cv::Mat fast(s.frame.size(), CV_8UC1), full(s.frame.size(), CV_8UC1);
      const int nf = m.classify(s.frame, fast, true);
      const int nl = m.classify(s.frame, full, false);
      EXPECT_EQ(nf, nl);
      EXPECT_EQ(cv::countNonZero(fast != full), 0) << noise << " " << threshold;
      EXPECT_EQ(nf, cv::countNonZero(full));
    }
}

TEST(BackgroundModel, RefineEdgesClearsMostlyBackgroundBorderPixels) {
  const cv::Vec3b bgc(100, 140, 180), person(170, 90, 40);
  auto mix = [&](double a) {
    cv::Vec3b c;
    for (int k = 0; k < 3; ++k) c[k] = cv::saturate_cast<uchar>(a * person[k] + (1 - a) * bgc[k]);
    return c;
  };
  const BackgroundModel m({solid(bgc)}, {});
  cv::Mat frame = solid(bgc);
  cv::rectangle(frame, {9, 9}, {40, 30}, mix(0.25), cv::FILLED);   // a faint 1-px ring...
  cv::rectangle(frame, {10, 10}, {39, 29}, mix(0.7), cv::FILLED);  // ...a strong one...
  cv::rectangle(frame, {11, 11}, {38, 28}, person, cv::FILLED);    // ...around the person
  cv::Mat raw(frame.size(), CV_8UC1), sil(frame.size(), CV_8UC1);
  ASSERT_EQ(m.classify(frame, raw), 32 * 22);
  CleanupOptions co;
  co.morphology_radius = 0;
  RunCleaner cleaner(co);
  cleaner.run(raw, sil);
  std::vector<cv::Point> removed;
  const int n = m.refine_edges(frame, cleaner.spans(), sil, removed, 0.5);
  EXPECT_EQ(n, 2 * 32 + 2 * 20);  // exactly the faint ring
  EXPECT_EQ(sil.at<std::uint8_t>(9, 9), 0);
  EXPECT_EQ(sil.at<std::uint8_t>(10, 10), 255);
  EXPECT_EQ(cv::countNonZero(sil), 30 * 20);
}

TEST(BackgroundModel, RejectsBadImages) {
  EXPECT_THROW(BackgroundModel({}, {}, "cam0"), Error);
  EXPECT_THROW(BackgroundModel({cv::Mat(4, 4, CV_8UC1, cv::Scalar(0))}, {}), Error);
  try {
    BackgroundModel({solid({1, 2, 3}, 64, 48), solid({1, 2, 3}, 32, 48)}, {}, "cam3");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cam3"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("32x48"), std::string::npos) << e.what();
  }
}

TEST(BackgroundOptions, CheckNamesTheField) {
  BackgroundOptions o;
  o.shadow_min_brightness = 1.5;
  try {
    o.check();
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("shadow_min_brightness"), std::string::npos);
  }
  o = {};
  o.noise_floor = 0;
  EXPECT_THROW(o.check(), Error);
}

TEST(BackgroundModel, AdaptationFollowsSlowLightChange) {
  const cv::Mat bg = solid({100, 140, 180});
  BackgroundModel m({bg}, {});
  const cv::Mat warmer = solid({120, 140, 160});  // white-balance shift: foreground before
  EXPECT_EQ(classify_count(m, warmer), 64 * 48);
  const cv::Mat none = cv::Mat::zeros(bg.size(), CV_8UC1);
  for (int i = 0; i < 200; ++i) m.adapt(warmer, none, 0.05);
  EXPECT_EQ(classify_count(m, warmer), 0);
}

}  // namespace
}  // namespace hullcap
