// A synthetic camera view with known masks, for tests and the benchmark when
// no studio take is given: a textured room, a person (shirt, trousers, skin
// face and hands), a cast shadow on the floor, small specks, sensor noise.
#pragma once

#include <opencv2/core.hpp>

#include <cstdint>

namespace hullcap {

struct SyntheticOptions {
  int width = 640;     // px
  int height = 480;    // px
  double noise = 2.0;  // 8-bit levels: Gaussian sensor noise sigma (frame and background)
  std::uint32_t seed = 1;
  bool shadow = true;   // a darker region of the same chromaticity on the floor
  int specks = 12;      // small foreground blobs that are not the person (noise)
  double offset = 0.0;  // fraction of the width: the person's horizontal shift
};

struct SyntheticScene {
  cv::Mat background;  // CV_8UC3 empty scene
  cv::Mat frame;       // CV_8UC3 with the person
  cv::Mat silhouette;  // CV_8UC1 0|255 true person mask (no specks, no shadow)
  cv::Mat skin;        // CV_8UC1 0|255 true skin mask
  cv::Mat shadow;      // CV_8UC1 0|255 where the floor is shadowed
};

SyntheticScene make_synthetic_scene(const SyntheticOptions& options);

}  // namespace hullcap
