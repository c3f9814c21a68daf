// The carving interface: visual hull of N silhouettes on a voxel grid, with a
// factory over backends (gold per-voxel reference, fast CPU, EGL/GPU).
// Contract (all backends): voxel v is occupied iff, for every camera i, the
// centre of v projects (Camera::project, lens distortion included) to a pixel
// (u, v) with round-half-up (floor(u + 0.5), floor(v + 0.5)) inside the image
// and masks[i] at that pixel is non-zero. A centre behind a camera or outside
// its image is carved. Threading: an instance is used by one thread at a time;
// the EGL backend owns its GL context and must be used from one thread.
#pragma once

#include "runtime/core/error.hpp"
#include "runtime/geometry/camera.hpp"
#include "runtime/geometry/voxel_grid.hpp"

#include <opencv2/core.hpp>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace hullcap {

enum class CarveBackend { kGold, kCpu, kEgl };

// Largest grid a carver accepts (1024^3): 128 MiB of occupancy bits, and
// linear indices stay well inside 32 bits.
inline constexpr std::int64_t kMaxCarveVoxels = std::int64_t{1} << 30;

struct CarveOptions {
  GridSpec grid = GridSpec::default_volume(128);  // the volume and its resolution (metres, cells)
  CarveBackend backend = CarveBackend::kCpu;
  int threads = 0;  // worker threads for CPU backends; 0 = TBB default
  // Throws hullcap::Error naming the field when invalid.
  void check() const;
};

class Carver {
 public:
  virtual ~Carver() = default;
  // masks: one CV_8UC1 image per camera of rig, each cameras[i].width x height.
  // out is reset to options.grid and filled. Throws hullcap::Error on a
  // mask-count or mask-size mismatch.
  virtual void carve(const Rig& rig, const std::vector<cv::Mat>& masks, Occupancy& out) = 0;
  [[nodiscard]] virtual std::string name() const = 0;

  // Returns the carver for options.backend. For kEgl, when EGL is unavailable
  // (no display, no driver, built without EGL) it returns an error message:
  // callers log it and fall back to kCpu.
  static Expected<std::unique_ptr<Carver>> create(const CarveOptions& options);
};

// Validates carve inputs for every backend: at least one camera, one CV_8UC1
// mask per camera at that camera's size; throws hullcap::Error naming the
// camera and what was expected.
void check_carve_inputs(const Rig& rig, const std::vector<cv::Mat>& masks);

CarveBackend parse_carve_backend(const std::string& name);  // "gold" | "cpu" | "egl"; throws Error
std::string to_string(CarveBackend backend);

}  // namespace hullcap
