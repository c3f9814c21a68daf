// The plain OpenCV segmentation the benchmarks compare against: absdiff with
// the background, grey, threshold, connected components (no shadow model, no
// clean-up, no skin). Kept here so the benchmark and `hullcap bench segment`
// time exactly the same baseline.
#pragma once

#include <opencv2/core.hpp>

namespace hullcap {

struct BaselineBuffers {
  cv::Mat diff;    // CV_8UC3
  cv::Mat grey;    // CV_8UC1
  cv::Mat mask;    // CV_8UC1 0 | 255
  cv::Mat labels;  // CV_32S
};

// Returns the number of components (background excluded). threshold in grey levels.
int segment_baseline(const cv::Mat& bgr, const cv::Mat& background, double threshold,
                     BaselineBuffers& b);

}  // namespace hullcap
