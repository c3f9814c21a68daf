// The fast carver's per-frame kernel, compiled twice from carve_kernel.inl:
// for the baseline x86-64 / any CPU (namespace portable) and with AVX2, FMA
// (namespace avx2, chosen at run time). Only plain structs cross
// this boundary, so no inline code is shared between the two builds.
#pragma once

#include "actors/carving/mask_tiles.hpp"

#include <array>
#include <cstdint>

namespace hullcap::carve_kernel {

// One camera's projection, as the kernels use it.
struct CamParams {
  double fx, skew, cx, fy, cy;  // pixels
  double k1, k2, p1, p2, k3;    // OpenCV distortion coefficients
  bool distorted;
  int width, height;  // pixels
  // Camera coordinates of voxel centres as an affine map of voxel indices:
  // centre(x, y, z) in camera space = origin + x * step_x + y * step_y + z * step_z.
  std::array<double, 3> origin, step_x, step_y, step_z;  // metres
  // The same map in homogeneous pixel coordinates (U, V, W) = K' * centre,
  // K' = [fx skew cx+0.5; 0 fy cy+0.5; 0 0 1]: without distortion
  // u + 0.5 = U / W and v + 0.5 = V / W (W = depth).
  std::array<double, 3> hom_origin, hom_x, hom_y, hom_z;
  // float32 of lane * hom_x + row * hom_y (index 3 = U, V, W; lane = i + 4 * row,
  // i < 4, row < 2): the float leaf path's lane offsets.
  std::array<std::array<float, 8>, 3> hom_lanes;
};

struct Counters {
  std::int64_t nodes = 0;        // octree nodes visited
  std::int64_t leaf_tests = 0;   // voxel x camera centre tests at leaves
  std::int64_t exact_tests = 0;  // of which decided by gold's arithmetic
};

// Gold's test of voxel (x, y, z) in camera c (Camera::project and the mask),
// compiled for the baseline ISA in cpu_carver.cpp.
using ExactFn = bool (*)(const void* context, int camera, int x, int y, int z);

struct Frame {
  int nx = 0, ny = 0, nz = 0;  // grid cells
  int cameras = 0;
  const CamParams* params = nullptr;    // per camera
  const MaskTileView* tiles = nullptr;  // per camera
  ExactFn exact = nullptr;
  const void* exact_context = nullptr;
  std::uint64_t* words = nullptr;  // occupancy, zeroed
  // Rows owned by different work items can share a word (nx % 64 != 0): OR
  // into the occupancy atomically.
  bool atomic_words = true;
  int block = 0;       // side of an octree root (voxels, a power of two)
  int bx = 0, bz = 0;  // blocks along x and z
  int by = 0;
  // A work item is a run of this many blocks along x (the last of a row
  // shorter): (run, y, z), runs fastest, then y. Where words are not
  // shared (atomic_words false) a run covers whole occupancy words.
  int run = 0;
  [[nodiscard]] int runs() const { return (bx + run - 1) / run; }
  [[nodiscard]] int items() const { return runs() * by * bz; }
};

namespace portable {
// Carves work items [first, last) (Frame::run). Adds to counters.
void carve_items(const Frame& frame, int first, int last, Counters& counters);
bool tiles_none(const MaskTileView& t, int x0, int y0, int x1, int y1);
bool tiles_all(const MaskTileView& t, int x0, int y0, int x1, int y1);
// The kernels' pixel-exact test of a rectangle at most 32 pixels wide and
// MaskTiles::kExactHeight tall, inside the image (tests).
void pixels_exact(const MaskTileView& t, int x0, int y0, int x1, int y1, bool& none, bool& all);
}  // namespace portable

// Built (x86-64 only, HULLCAP_CARVE_HAVE_AVX2) with -mavx2 -mfma: call only
// where the CPU has both (cpu_carver.cpp checks).
namespace avx2 {
void carve_items(const Frame& frame, int first, int last, Counters& counters);
void pixels_exact(const MaskTileView& t, int x0, int y0, int x1, int y1, bool& none, bool& all);
}  // namespace avx2

}  // namespace hullcap::carve_kernel
