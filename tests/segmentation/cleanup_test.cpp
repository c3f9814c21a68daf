#include "actors/segmentation/cleanup.hpp"
#include "runtime/core/error.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

namespace hullcap {
namespace {

cv::Mat person_with_hole_and_specks() {
  cv::Mat m = cv::Mat::zeros(120, 160, CV_8UC1);
  cv::ellipse(m, {80, 60}, {30, 45}, 0, 0, 360, 255, cv::FILLED);
  cv::circle(m, {80, 60}, 8, 0, cv::FILLED);          // a hole inside the person
  cv::rectangle(m, {5, 5}, {8, 8}, 255, cv::FILLED);  // a 4x4 speck
  cv::circle(m, {150, 110}, 3, 255, cv::FILLED);      // another speck
  return m;
}

TEST(RunCleaner, RemovesSmallBlobsAndFillsHoles) {
  cv::Mat mask = person_with_hole_and_specks();
  cv::Mat out(mask.size(), CV_8UC1);
  CleanupOptions o;
  o.morphology_radius = 0;
  RunCleaner c(o);
  const CleanupStats s = c.run(mask, out);
  EXPECT_EQ(s.components, 3);
  EXPECT_EQ(s.kept, 1);
  EXPECT_EQ(out.at<std::uint8_t>(60, 80), 255);  // hole filled
  EXPECT_EQ(out.at<std::uint8_t>(6, 6), 0);      // speck gone
  EXPECT_EQ(out.at<std::uint8_t>(110, 150), 0);
  cv::Mat truth = cv::Mat::zeros(mask.size(), CV_8UC1);
  cv::ellipse(truth, {80, 60}, {30, 45}, 0, 0, 360, 255, cv::FILLED);
  EXPECT_EQ(cv::countNonZero(out != truth), 0);
  EXPECT_EQ(s.pixels, cv::countNonZero(truth));
}

TEST(RunCleaner, HoleOpenToTheBorderIsNotFilled) {
  cv::Mat mask = cv::Mat::zeros(50, 50, CV_8UC1);
  cv::rectangle(mask, {10, 10}, {40, 40}, 255, cv::FILLED);
  cv::rectangle(mask, {20, 0}, {25, 30}, 0, cv::FILLED);  // a notch from the top border
  const cv::Mat before = mask.clone();
  cv::Mat out(mask.size(), CV_8UC1);
  CleanupOptions o;
  o.morphology_radius = 0;
  RunCleaner(o).run(mask, out);
  EXPECT_EQ(cv::countNonZero(out != before), 0);
}

TEST(RunCleaner, DiagonalGapIsAHoleOnlyFor4ConnectedBackground) {
  // A ring closed only by diagonal steps: 8-connected foreground encloses the
  // centre pixel, which the 4-connected background cannot leave.
  cv::Mat mask = cv::Mat::zeros(7, 7, CV_8UC1);
  mask.at<std::uint8_t>(2, 3) = mask.at<std::uint8_t>(3, 2) = 255;
  mask.at<std::uint8_t>(3, 4) = mask.at<std::uint8_t>(4, 3) = 255;
  cv::Mat out(mask.size(), CV_8UC1);
  CleanupOptions o;
  o.morphology_radius = 0;
  RunCleaner c(o);
  const CleanupStats s = c.run(mask, out);
  EXPECT_EQ(s.components, 1);
  EXPECT_EQ(out.at<std::uint8_t>(3, 3), 255);
  EXPECT_EQ(s.pixels, 5);
}

TEST(RunCleaner, MatchesOpenCvReferenceOnRandomMasks) {
  cv::RNG rng(7);
  for (int trial = 0; trial < 40; ++trial) {
    const int w = rng.uniform(8, 200);
    const int h = rng.uniform(8, 150);
    cv::Mat noise(h, w, CV_8UC1);
    rng.fill(noise, cv::RNG::UNIFORM, 0, 256);
    cv::Mat mask;
    cv::GaussianBlur(noise, noise, cv::Size(0, 0), rng.uniform(0.5, 3.0));
    cv::threshold(noise, mask, rng.uniform(120, 135), 255, cv::THRESH_BINARY);
    CleanupOptions o;
    o.morphology_radius = rng.uniform(0, 3);
    o.min_component_fraction = rng.uniform(0.0, 0.5);
    o.fill_holes = rng.uniform(0, 4) != 0;
    cv::Mat ref;
    const CleanupStats rs = cleanup_reference(mask, o, ref);
    cv::Mat m = mask.clone();
    cv::Mat out(mask.size(), CV_8UC1);
    RunCleaner c(o);
    const CleanupStats fs = c.run(m, out);
    ASSERT_EQ(cv::countNonZero(out != ref), 0) << "trial " << trial << " " << w << "x" << h;
    EXPECT_EQ(fs.components, rs.components);
    EXPECT_EQ(fs.kept, rs.kept);
    EXPECT_EQ(fs.pixels, rs.pixels);
    // Spans cover exactly the result.
    cv::Mat from_spans = cv::Mat::zeros(mask.size(), CV_8UC1);
    for (const RowSpan& s : c.spans()) from_spans.row(s.y).colRange(s.x0, s.x1).setTo(255);
    ASSERT_EQ(cv::countNonZero(from_spans != out), 0);
  }
}

TEST(RunCleaner, EmptyAndFullMasks) {
  RunCleaner c;
  cv::Mat empty = cv::Mat::zeros(30, 41, CV_8UC1);
  cv::Mat out(empty.size(), CV_8UC1, cv::Scalar(7));
  EXPECT_EQ(c.run(empty, out).pixels, 0);
  EXPECT_EQ(cv::countNonZero(out), 0);
  cv::Mat full(30, 41, CV_8UC1, cv::Scalar(255));
  EXPECT_EQ(c.run(full, out).pixels, 30 * 41);
}

TEST(CleanupOptions, CheckNamesTheField) {
  CleanupOptions o;
  o.morphology_radius = -1;
  try {
    o.check();
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("morphology_radius"), std::string::npos);
  }
  o = {};
  o.min_component_fraction = 2;
  EXPECT_THROW(o.check(), Error);
}

}  // namespace
}  // namespace hullcap
