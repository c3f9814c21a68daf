// Per-pixel background model of one camera, Horprasert-style: brightness
// distortion (alpha) and chromaticity distortion (CD) against the learned mean,
// normalised by the per-pixel spread, so cast shadows are not foreground.
#pragma once

#include "actors/segmentation/cleanup.hpp"

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace hullcap {

struct BackgroundOptions {
  double noise_floor = 3.0;       // 8-bit levels: least per-pixel spread (the spread of one image)
  double chroma_threshold = 3.5;  // spreads: chromaticity distortion above this is foreground
  double brightness_threshold = 3.5;  // spreads: a brightness change below this is noise
  // Ratio: a pixel darker than this fraction of the mean is foreground even
  // with the background's chromaticity (between it and 1: shadow).
  double shadow_min_brightness = 0.5;
  // Ratio: brighter than this multiple of the mean is foreground.
  double highlight_max_brightness = 1.3;
  // Fraction of the local background contrast (8-bit levels, 5x5 neighbourhood)
  // added to the spread: JPEG ringing, chroma subsampling and sub-pixel shifts
  // all concentrate on edges and fine texture.
  double edge_spread = 0.1;
  // Throws hullcap::Error naming the bad field.
  void check() const;
};

// Immutable after learning, except for adapt(). Threading: classify() may run
// on several threads at once; adapt() needs exclusive access.
class BackgroundModel {
 public:
  BackgroundModel() = default;
  // frames: one or more CV_8UC3 BGR empty-scene images of identical size.
  // `what` names the camera in errors. Throws hullcap::Error on an empty list,
  // a wrong type or differing sizes.
  BackgroundModel(const std::vector<cv::Mat>& frames, const BackgroundOptions& options,
                  const std::string& what = "background");

  // Writes 255 where bgr is foreground, 0 for background or shadow. bgr must
  // be CV_8UC3 of size(); out must be CV_8UC1 of size() (not reallocated).
  // Returns the number of foreground pixels. fast_path skips the float test
  // for blocks well inside the noise (same result; false = every pixel
  // through the full test, for tests).
  int classify(const cv::Mat& bgr, cv::Mat& out, bool fast_path = true) const;

  // Sub-pixel edge decision: a pixel on the silhouette's border whose change
  // from the background, projected on the change of the most changed
  // silhouette pixel within 2 px (taken as the person's colour), is below
  // half of it is mostly background (a mixed or JPEG-smeared pixel) and is
  // cleared. spans: the silhouette's spans; removed: scratch (reused).
  // Returns the number of cleared pixels.
  int refine_edges(const cv::Mat& bgr, const std::vector<RowSpan>& spans, cv::Mat& silhouette,
                   std::vector<cv::Point>& removed, double fraction = 0.5) const;

  // Blends the mean towards bgr by `rate` (per frame) where mask is zero
  // (pixels seen as background), for gradual light changes.
  void adapt(const cv::Mat& bgr, const cv::Mat& mask, double rate);

  [[nodiscard]] cv::Size size() const { return mean_.size(); }
  [[nodiscard]] int frames_learned() const { return frames_; }
  [[nodiscard]] const cv::Mat& mean() const { return mean_; }      // CV_8UC3, rounded
  [[nodiscard]] const cv::Mat& spread() const { return spread_; }  // CV_32F, 8-bit levels

 private:
  void update_thresholds();

  BackgroundOptions options_;
  int frames_ = 0;
  cv::Mat mean_;      // CV_8UC3 per-pixel mean colour
  cv::Mat mean_f_;    // CV_32FC3, kept only for adaptation (exact slow drift)
  cv::Mat spread_;    // CV_32F per-pixel spread of a frame minus the mean (levels)
  cv::Mat chroma_k_;  // CV_32F (chroma_threshold * spread)^2, precomputed per pixel
  cv::Mat quick_;     // CV_8UC3 per-channel |I - E| below which a pixel is surely background
};

}  // namespace hullcap
