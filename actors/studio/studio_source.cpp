#include "actors/studio/studio_source.hpp"

#include "runtime/core/error.hpp"

#include <tbb/parallel_for.h>
#include <opencv2/imgcodecs.hpp>

namespace hullcap {

void StudioOptions::check() const {
  render.check();
  volume.check();
  if (jpeg_quality < 0 || jpeg_quality > 100) {
    throw Error(
        fmt::format("studio: jpeg_quality must be in 0..100 (0 = off), got {}", jpeg_quality));
  }
}

StudioSource::StudioSource(std::vector<BodyPose> frames, double fps, Rig rig, StudioOptions options)
    : frames_(std::move(frames)),
      fps_(fps),
      options_(std::move(options)),
      renderer_(std::move(rig), options_.render) {
  options_.check();
  if (!(fps_ > 0)) throw Error(fmt::format("studio: fps must be > 0, got {}", fps_));
}

StudioSource::StudioSource(const MotionClip& clip, Rig rig, StudioOptions options)
    : StudioSource(clip.frames, clip.fps, std::move(rig), std::move(options)) {}

const BodyPose& StudioSource::pose(int frame) const {
  HULLCAP_CHECK(frame >= 0 && frame < frames(), "frame {} out of range 0..{}", frame, frames());
  return frames_[static_cast<std::size_t>(frame)];
}

void StudioSource::render(int frame, std::span<cv::Mat> images, std::span<cv::Mat> silhouettes,
                          std::span<cv::Mat> skins) const {
  const int n = cameras();
  HULLCAP_CHECK(static_cast<int>(images.size()) == n, "render: {} images for {} cameras",
                images.size(), n);
  HULLCAP_CHECK(silhouettes.empty() || static_cast<int>(silhouettes.size()) == n,
                "render: {} silhouettes for {} cameras", silhouettes.size(), n);
  HULLCAP_CHECK(skins.empty() || static_cast<int>(skins.size()) == n,
                "render: {} skin masks for {} cameras", skins.size(), n);
  const Scene scene = renderer_.prepare(pose(frame));
  std::vector<CameraTargets> targets(static_cast<std::size_t>(n));
  for (int c = 0; c < n; ++c) {
    const auto i = static_cast<std::size_t>(c);
    targets[i].bgr = &images[i];
    targets[i].silhouette = silhouettes.empty() ? nullptr : &silhouettes[i];
    targets[i].skin = skins.empty() ? nullptr : &skins[i];
  }
  renderer_.render_all(scene, static_cast<std::uint64_t>(frame), targets);
  if (options_.jpeg_quality > 0) {
    tbb::parallel_for(0, n, [&](int c) {
      cv::Mat& img = images[static_cast<std::size_t>(c)];
      std::vector<unsigned char> bytes;
      cv::imencode(".jpg", img, bytes, {cv::IMWRITE_JPEG_QUALITY, options_.jpeg_quality});
      // Decodes into the caller's buffer (same size and type): no reallocation.
      cv::Mat decoded = cv::imdecode(bytes, cv::IMREAD_COLOR, &img);
      if (decoded.data != img.data) decoded.copyTo(img);
    });
  }
}

void StudioSource::render_background(int camera, cv::Mat& bgr, int frame) const {
  renderer_.render_background(camera, static_cast<std::uint64_t>(frame), bgr);
}

TruthRecord StudioSource::truth(int frame) const {
  const BodyPose& p = pose(frame);
  TruthRecord r;
  r.frame = frame;
  r.t = frame / fps_;
  r.joints = truth_from_body(p);
  bool inside = p.in_volume;
  for (const auto& j : p.joints) {
    inside = inside && (j.array() >= options_.volume.min.array()).all() &&
             (j.array() <= options_.volume.max.array()).all();
  }
  r.in_volume = inside;
  return r;
}

}  // namespace hullcap
