// Visibility of the carved hull from each camera (the paper's item buffer) and
// the voxel sets the tracker consumes: V_all / V_shape (visible surface) and
// V_skin (visible voxels that project onto skin in every camera that sees them).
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

// What the tracker consumes for one frame set. Every set holds linear voxel
// indices (GridSpec::index), sorted ascending, without duplicates.
struct ReconstructionSets {
  GridSpec grid;
  Occupancy hull;                      // all carved voxels
  std::vector<std::uint32_t> surface;  // occupied, fewer than 26 occupied neighbours
  std::vector<std::uint32_t> visible;  // surface voxels seen by >= 1 camera (V_shape = V_all)
  std::vector<std::uint32_t> skin;     // V_skin, a subset of visible
  std::vector<std::vector<std::uint32_t>> seen_by;  // per camera: the visible voxels it sees
  bool empty = true;  // nothing carved (empty masks, cameras that miss the box): sets are empty
};

enum class VisibilityBackend { kCpu, kEgl };

struct VisibilityOptions {
  VisibilityBackend backend = VisibilityBackend::kCpu;
  // The item buffer is rendered at 1/downsample of each camera's resolution in
  // each axis (1 = full resolution; 2 = half, what the 2 ms budget at 128^3 uses).
  int downsample = 2;  // integer factor, 1..8
  // A surface voxel is splatted as a square of side footprint_scale x its
  // projected size (the projected voxel diagonal), so neighbours leave no holes.
  double footprint_scale = 1.0;  // unitless, 0.5..4
  int threads = 0;               // worker threads for the CPU backend; 0 = TBB default
  // Throws hullcap::Error naming the field when invalid.
  void check() const;
};

// Contract (all backends): out.hull = hull; out.surface = occupied voxels with
// fewer than 26 occupied neighbours (outside the grid counts as empty); a
// surface voxel is seen by camera i when it wins the depth test (nearest
// along the view ray) in at least one pixel of camera i's item buffer;
// visible = union of seen_by; skin = visible voxels whose centre projects
// (round-half-up, as the carver) onto a non-zero pixel of skin_masks[i] for
// every camera i that sees them. skin_masks may be empty (then skin is empty);
// otherwise one CV_8UC1 mask per camera at its resolution, else hullcap::Error.
// Threading: an instance is used by one thread at a time.
class Visibility {
 public:
  virtual ~Visibility() = default;
  virtual void compute(const Rig& rig, const Occupancy& hull,
                       const std::vector<cv::Mat>& skin_masks, ReconstructionSets& out) = 0;
  [[nodiscard]] virtual std::string name() const = 0;

  // kCpu always succeeds; kEgl returns an error message when EGL is unavailable
  // (callers log it and fall back to kCpu). The EGL backend provides
  // create_egl_visibility(const VisibilityOptions&) in
  // actors/visibility/egl/egl_visibility.hpp, with the same return type.
  static Expected<std::unique_ptr<Visibility>> create(const VisibilityOptions& options);
};

// Occupied voxels with fewer than 26 occupied neighbours, ascending.
std::vector<std::uint32_t> surface_voxels(const Occupancy& hull);
// The same into out (replaced; its capacity is reused).
void surface_voxels(const Occupancy& hull, std::vector<std::uint32_t>& out);

VisibilityBackend parse_visibility_backend(const std::string& name);  // "cpu" | "egl"; throws Error
std::string to_string(VisibilityBackend backend);

}  // namespace hullcap
