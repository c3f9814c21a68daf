#include "actors/segmentation/baseline.hpp"

#include <opencv2/imgproc.hpp>

namespace hullcap {

int segment_baseline(const cv::Mat& bgr, const cv::Mat& background, double threshold,
                     BaselineBuffers& b) {
  cv::absdiff(bgr, background, b.diff);
  cv::cvtColor(b.diff, b.grey, cv::COLOR_BGR2GRAY);
  cv::threshold(b.grey, b.mask, threshold, 255, cv::THRESH_BINARY);
  return cv::connectedComponents(b.mask, b.labels, 8, CV_32S) - 1;
}

}  // namespace hullcap
