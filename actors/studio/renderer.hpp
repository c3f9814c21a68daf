// Ray-casting renderer of the studio: the performer's body over a static
// textured room, soft floor shadows, per-camera gain / white balance, sensor
// noise, and the true silhouette and skin masks.
#pragma once

#include "actors/studio/body.hpp"
#include "runtime/geometry/camera.hpp"

#include <opencv2/core.hpp>

#include <cstdint>
#include <span>
#include <vector>

namespace hullcap {

struct RenderOptions {
  double noise = 2.0;                  // sensor noise sigma, 8-bit levels (Gaussian; 0 = none)
  std::uint64_t seed = 1;              // noise and per-camera colour variations
  bool shadows = true;                 // soft floor shadows under the performer
  double shadow_strength = 0.45;       // ratio of the floor's light removed at the darkest
  double gain_jitter = 0.08;           // ratio: per-camera gain within 1 +- this
  double white_balance_jitter = 0.05;  // ratio: per-camera red / blue gain within 1 +- this
  BodyOptions body;                    // appearance (skin tone, sleeves, girth)

  void check() const;  // throws hullcap::Error naming the bad field
};

// The floor shadow of one instant: darkness 0..1 on a grid of floor cells.
struct ShadowMap {
  Eigen::Vector2d min{0, 0};  // world metres, corner of cell (0, 0)
  double cell = 0.02;         // metres
  int nx = 0, ny = 0;
  std::vector<float> darkness;                           // nx * ny, row-major in y
  [[nodiscard]] float sample(double x, double y) const;  // bilinear, 0 outside
};

// What one instant needs: the dressed body and its shadow.
struct Scene {
  Body body;
  ShadowMap shadow;
};

// Per-camera outputs of one frame. `bgr` is 8UC3; `silhouette` and `skin`
// (8UC1, 0 / 255) are optional. Buffers are (re)allocated only when their size
// or type differs, so pooled buffers are written in place.
struct CameraTargets {
  cv::Mat* bgr = nullptr;
  cv::Mat* silhouette = nullptr;
  cv::Mat* skin = nullptr;
};

// Construction precomputes, per camera, the ray of every pixel, the floor
// point it sees and the clean background image. Rendering is const and
// thread-safe; it is parallel over rows (TBB) inside one camera, and
// render_all() is parallel over cameras too. Results depend only on the
// inputs and the seed, never on thread scheduling.
class Renderer {
 public:
  Renderer(Rig rig, RenderOptions options);

  [[nodiscard]] const Rig& rig() const { return rig_; }
  [[nodiscard]] const RenderOptions& options() const { return options_; }

  // Dresses a pose and computes its floor shadow.
  [[nodiscard]] Scene prepare(const BodyPose& pose) const;
  [[nodiscard]] Scene prepare(Body body) const;

  // One camera of frame `frame` (the frame number keys the noise).
  void render(const Scene& scene, int camera, std::uint64_t frame, const CameraTargets& out) const;
  // Every camera; `out` has one entry per camera.
  void render_all(const Scene& scene, std::uint64_t frame,
                  std::span<const CameraTargets> out) const;
  // The empty scene as camera `camera` sees it, with sensor noise keyed by `frame`.
  void render_background(int camera, std::uint64_t frame, cv::Mat& bgr) const;
  // The empty scene without noise.
  [[nodiscard]] const cv::Mat& clean_background(int camera) const;
  // Per-camera colour gains (B, G, R) applied to everything the camera sees.
  [[nodiscard]] Eigen::Vector3f camera_gain(int camera) const;

 private:
  struct CameraData {
    Eigen::Vector3d centre;
    std::vector<Eigen::Vector3f> rays;      // unit world rays, one per pixel
    std::vector<Eigen::Vector2f> floor_xy;  // floor point seen, or NaN if a wall
    cv::Mat background;                     // clean BGR, gains applied
    Eigen::Vector3f gain_bgr;
  };
  void add_noise(cv::Mat& bgr, int camera, std::uint64_t frame, std::uint64_t kind) const;
  void shade_shadows(const ShadowMap& shadow, int camera, cv::Mat& bgr) const;

  Rig rig_;
  RenderOptions options_;
  std::array<Eigen::Vector3f, kNumAlbedos> albedo_{};
  std::vector<CameraData> cams_;
  std::vector<std::int8_t> noise_table_;  // Gaussian, sigma = options.noise
};

// All images tiled into one (columns chosen for a roughly 4:3 sheet), each
// labelled with its camera index. Images may differ in size; 8UC1 or 8UC3.
cv::Mat contact_sheet(std::span<const cv::Mat> images, int columns = 0);
// A view of the masks over the frame: outside the silhouette darkened, skin in magenta.
cv::Mat mask_overlay(const cv::Mat& bgr, const cv::Mat& silhouette, const cv::Mat& skin);

}  // namespace hullcap
