// Per-camera segmentation of the paper's section 2.1: background test
// (shadows rejected), clean-up to the person's silhouette, skin inside it;
// and a mask set over all cameras of a frame set, parallel over cameras.
#pragma once

#include "actors/segmentation/background_model.hpp"
#include "actors/segmentation/cleanup.hpp"
#include "actors/segmentation/skin_lut.hpp"
#include "runtime/geometry/camera.hpp"

#include <opencv2/core.hpp>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace hullcap {

struct SegmentationOptions {
  BackgroundOptions background;  // the distortion thresholds (see background_model.hpp)
  CleanupOptions cleanup;        // morphology radius, component fraction, hole filling
  double adaptation_rate =
      0.0;  // per frame, in [0, 1): background drift outside the silhouette; 0 = off
  double covered_fraction =
      0.9;  // of the image, in (0, 1]: raw foreground above it flags "covered"
  // On a covered camera, write an all-foreground silhouette (the camera then
  // carves nothing away) instead of an empty one (which carves everything).
  bool covered_as_full = true;
  // Clear silhouette border pixels that are mostly background (mixed or
  // JPEG-smeared), see BackgroundModel::refine_edges.
  bool refine_edges = true;
  double edge_fraction = 0.3;  // ratio in [0, 1]: least coverage of a border pixel kept
  bool skin = true;            // compute skin masks (false: skin is written all zero)
  std::string
      skin_table;  // path of a skin table; empty = the shipped one (default_skin_table_path)
  double skin_threshold = -1.0;  // probability in [0, 1]; < 0 = the table's trained threshold
  // Throws hullcap::Error naming the bad field.
  void check() const;
};

// What happened on one camera's frame. Flags, not failures: the pipeline
// counts and traces them.
struct SegmentStats {
  int foreground_pixels = 0;  // raw background test, before clean-up
  int silhouette_pixels = 0;  // after clean-up and hole filling
  int skin_pixels = 0;
  int components = 0;           // 8-connected components after morphology
  int kept = 0;                 // components kept in the silhouette
  bool empty = false;           // no silhouette (person out of view)
  bool covered = false;         // (nearly) all foreground: camera covered or the light changed
  std::int64_t elapsed_ns = 0;  // wall time of segment()
};

// Loads the options' skin table (or the shipped one) into a classifier.
// Throws hullcap::Error naming the file.
std::shared_ptr<const SkinClassifier> load_skin_classifier(const SegmentationOptions& options);

// One camera. Threading: one thread at a time per instance (it owns scratch
// buffers); the skin classifier is shared read-only.
class Segmenter {
 public:
  // backgrounds: one or more CV_8UC3 BGR empty-scene images of this camera.
  // Throws hullcap::Error naming `camera` on bad options or images.
  Segmenter(const SegmentationOptions& options, const std::vector<cv::Mat>& backgrounds,
            std::shared_ptr<const SkinClassifier> skin, std::string camera = "camera");
  // As above, loading the skin table from the options.
  Segmenter(const SegmentationOptions& options, const std::vector<cv::Mat>& backgrounds,
            std::string camera = "camera");

  // bgr: CV_8UC3 of the background's size (else hullcap::Error naming the
  // camera and both sizes). silhouette, skin: written CV_8UC1 0 | 255, skin a
  // subset of silhouette; they are (re)allocated only when empty or of the
  // wrong size or type, so passing the same buffers again allocates nothing.
  // stats may be null.
  void segment(const cv::Mat& bgr, cv::Mat& silhouette, cv::Mat& skin, SegmentStats* stats);

  [[nodiscard]] const std::string& camera() const { return camera_; }
  [[nodiscard]] cv::Size size() const { return background_.size(); }
  [[nodiscard]] const BackgroundModel& background() const { return background_; }

 private:
  SegmentationOptions options_;
  std::string camera_;
  BackgroundModel background_;
  RunCleaner cleaner_;
  std::shared_ptr<const SkinClassifier> skin_;
  cv::Mat raw_;                     // background test result, also the morphology scratch
  std::vector<cv::Point> removed_;  // refine_edges scratch
};

// The masks of one frame set, one entry per camera.
struct MaskSet {
  std::vector<cv::Mat> silhouettes;  // CV_8UC1, 0 | 255
  std::vector<cv::Mat> skins;        // CV_8UC1, 0 | 255, inside the silhouette
  std::vector<SegmentStats> stats;
  [[nodiscard]] int empty_count() const;
  [[nodiscard]] int covered_count() const;
};

// All cameras of a rig. Threading: segment() runs the cameras in parallel
// (tbb::parallel_for); one segment() call at a time per instance.
class MaskSetSegmenter {
 public:
  // backgrounds[i]: camera i's empty-scene images. With a rig, their count
  // must equal the rig's cameras and their sizes the cameras' sizes; errors
  // name the camera and both sizes.
  MaskSetSegmenter(const SegmentationOptions& options,
                   const std::vector<std::vector<cv::Mat>>& backgrounds, const Rig* rig = nullptr);

  // frames[i]: camera i's BGR image. out's buffers are reused between calls.
  void segment(const std::vector<cv::Mat>& frames, MaskSet& out);
  [[nodiscard]] int cameras() const { return static_cast<int>(cameras_.size()); }
  [[nodiscard]] Segmenter& camera(int i) { return cameras_[static_cast<std::size_t>(i)]; }

 private:
  std::vector<Segmenter> cameras_;
};

}  // namespace hullcap
