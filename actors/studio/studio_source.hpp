// The studio as a camera source: renders frame i of a motion clip into
// caller-provided buffers (so a pipeline can hand it pooled images) and gives
// the truth of frame i. Pure: no flow graph; rendering runs TBB inside.
#pragma once

#include "actors/studio/renderer.hpp"
#include "runtime/core/joints.hpp"
#include "runtime/geometry/voxel_grid.hpp"
#include "runtime/motion/motion.hpp"
#include "runtime/poses/poses_io.hpp"

#include <opencv2/core.hpp>

#include <span>
#include <vector>

namespace hullcap {

struct StudioOptions {
  RenderOptions render;                           // noise, seed, shadows, appearance
  GridSpec volume = GridSpec::default_volume(8);  // truth's in_volume: all joints inside this box
  // JPEG quality (1..100) of an in-memory encode / decode round trip applied
  // to each image, so a live pipeline sees MJPEG webcam artefacts; 0 = off.
  int jpeg_quality = 0;

  void check() const;  // throws hullcap::Error naming the bad field
};

class StudioSource {
 public:
  // `frames` are the performer's poses at t = i / fps (world metres).
  StudioSource(std::vector<BodyPose> frames, double fps, Rig rig, StudioOptions options);
  // A motion clip (runtime/motion): its frames at its fps.
  StudioSource(const MotionClip& clip, Rig rig, StudioOptions options);

  [[nodiscard]] int frames() const { return static_cast<int>(frames_.size()); }
  [[nodiscard]] double fps() const { return fps_; }
  [[nodiscard]] int cameras() const { return renderer_.rig().size(); }
  [[nodiscard]] const Rig& rig() const { return renderer_.rig(); }
  [[nodiscard]] const Renderer& renderer() const { return renderer_; }
  [[nodiscard]] const BodyPose& pose(int frame) const;

  // Renders every camera of `frame` into images[c] (8UC3 BGR), and the true
  // masks into silhouettes[c] / skins[c] when those spans are not empty.
  // Buffers of the right size and type are written in place. Thread-safe:
  // several frames may render at once.
  void render(int frame, std::span<cv::Mat> images, std::span<cv::Mat> silhouettes = {},
              std::span<cv::Mat> skins = {}) const;
  // The empty scene of camera `camera` (noise keyed by `frame`).
  void render_background(int camera, cv::Mat& bgr, int frame = 0) const;
  // Ground truth of `frame`: the 15 joints (DESIGN.md definitions) and
  // whether the performer is inside the capture volume.
  [[nodiscard]] TruthRecord truth(int frame) const;

 private:
  std::vector<BodyPose> frames_;
  double fps_;
  StudioOptions options_;
  Renderer renderer_;
};

}  // namespace hullcap
