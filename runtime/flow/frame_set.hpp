// The message that leaves the cameras: one frame set = the N images of one
// instant, each in a pooled buffer, with per-camera capture times.
#pragma once

#include "runtime/pool/buffer_pool.hpp"

#include <opencv2/core/mat.hpp>

#include <array>
#include <cstdint>

namespace hullcap {

// One camera image in a pooled block. Immutable once shared (see PooledBuffer).
struct Image {
  PooledBuffer buffer;
  int width = 0;       // [px]
  int height = 0;      // [px]
  int type = CV_8UC3;  // OpenCV element type, e.g. CV_8UC3 (BGR) or CV_8UC1 (mask)

  // A cv::Mat header over the pooled block, no copy; valid while `buffer` lives.
  [[nodiscard]] cv::Mat mat() const { return buffer.view(height, width, type); }
  [[nodiscard]] bool empty() const { return !buffer; }
};

// The N images of one instant. A fixed array rather than a vector so that a
// frame set costs no allocation. Copying shares the buffers (reference count).
struct FrameSet {
  static constexpr int kMaxCameras = 16;

  std::uint64_t frame_id = 0;  // source frame number (0, 1, 2, ... for a take)
  int camera_count = 0;        // images[0 .. camera_count-1] are set
  std::array<Image, kMaxCameras> images{};
  std::array<std::int64_t, kMaxCameras> capture_ns{};  // CLOCK_MONOTONIC [ns] per camera

  // Earliest capture time of the set [ns]; 0 when there is no camera.
  [[nodiscard]] std::int64_t earliest_capture_ns() const;
};

}  // namespace hullcap
