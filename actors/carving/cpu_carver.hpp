// The fast CPU carver: coarse-to-fine over an octree of voxel blocks. Per
// frame each mask is summarised in one pass (pixel bits, 4x4-tile any / all
// bits). A block's voxel centres are bounded in each image (interval
// arithmetic through the lens distortion) and tested against the tiles:
// wholly outside -> carved; wholly inside -> that camera is dropped for the
// subtree; otherwise recurse. Leaves test each voxel centre (AVX2 where the
// CPU has it, chosen at run time, else portable code); a projection that
// lands within 1e-7 px of a pixel-rounding boundary is recomputed with exactly
// gold's arithmetic, so the result is bit-identical to GoldCarver.
// Threading: with options.threads == 1 a carve runs on the calling thread
// alone (the pipeline's way: several frames in flight); otherwise rows of
// octree blocks are spread over a TBB arena.
#pragma once

#include "actors/carving/carver.hpp"

#include <memory>

namespace hullcap {

// Which leaf / traversal kernel a CpuCarver runs.
enum class CpuKernel {
  kAuto,      // AVX2 + FMA where the CPU has them, else portable
  kPortable,  // baseline x86-64 / any CPU
  kAvx2,      // AVX2 + FMA; the constructor throws Error where the CPU lacks them
};

class CpuCarver final : public Carver {
 public:
  explicit CpuCarver(const CarveOptions& options, CpuKernel kernel = CpuKernel::kAuto);
  ~CpuCarver() override;
  void carve(const Rig& rig, const std::vector<cv::Mat>& masks, Occupancy& out) override;
  [[nodiscard]] std::string name() const override { return "cpu"; }
  // The kernel in use (never kAuto).
  [[nodiscard]] CpuKernel kernel() const { return kernel_; }
  // Whether this build and this CPU can run CpuKernel::kAvx2.
  static bool avx2_available();

  struct Stats {
    std::int64_t nodes = 0;        // octree nodes visited
    std::int64_t leaf_tests = 0;   // voxel x camera centre tests at leaves
    std::int64_t exact_tests = 0;  // of which recomputed with gold's arithmetic
  };
  // Counters of the last carve() (for profiling and tests).
  [[nodiscard]] Stats last_stats() const;

 private:
  struct Impl;
  CarveOptions options_;
  CpuKernel kernel_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hullcap
