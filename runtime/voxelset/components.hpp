// 26-connected components of a voxel set, labelled on a dense scratch volume
// that is allocated once per grid and reused between calls (no per-frame
// allocation once the output vectors have grown).
#pragma once

#include "runtime/voxelset/voxel_set.hpp"

#include <cstdint>
#include <span>
#include <vector>

namespace hullcap {

// The components of one labelled set. Members are positions into the span
// that was labelled (not voxel ids), grouped by component; components are
// ordered by size, largest first (ties: smallest first member first).
struct Components {
  std::vector<std::uint32_t> members;
  std::vector<std::uint32_t> offsets{0};  // component k = members[offsets[k], offsets[k+1])

  [[nodiscard]] std::size_t count() const { return offsets.size() - 1; }
  [[nodiscard]] std::size_t size(std::size_t k) const { return offsets[k + 1] - offsets[k]; }
  [[nodiscard]] std::span<const std::uint32_t> component(std::size_t k) const {
    return {members.data() + offsets[k], size(k)};
  }
  // Voxel ids of component k (sorted), given the span that was labelled.
  void ids(std::size_t k, VoxelSpan labelled, VoxelIds& out) const;
};

// Not thread-safe: one labeler per thread.
class ComponentLabeler {
 public:
  ComponentLabeler() = default;
  // Labels the 26-connected components of ids (sorted or not, no duplicates)
  // on grid. Components smaller than min_size voxels are dropped.
  void label(const GridSpec& grid, VoxelSpan ids, Components& out, std::size_t min_size = 1);
  // Allocates (and first-touches) the dense scratch volume for grid now
  // rather than on the first label() call; a later call on the same grid is free.
  void prepare(const GridSpec& grid);

 private:
  GridSpec grid_{};
  bool ready_ = false;
  std::uint32_t epoch_ = 0;
  std::vector<std::uint32_t> stamp_;  // dense: epoch_ when the voxel is in the current set
  std::vector<std::uint32_t> slot_;   // dense: position of the voxel in the current span
  std::vector<std::uint32_t> label_;  // per position: component, or kUnvisited
  std::vector<std::uint32_t> stack_;
  std::vector<std::uint32_t> order_;
  std::vector<std::uint32_t> sizes_;
  std::vector<std::uint32_t> first_;
};

// The component of comps whose voxel (centre) lies nearest to p; -1 when empty.
// points[i] is the centre of the labelled span's i-th voxel.
int nearest_component(const Components& comps, std::span<const Point3f> points,
                      const Eigen::Vector3d& p, double* distance = nullptr);
// The component nearest (smallest voxel-to-voxel distance) to a reference
// point set; -1 when either is empty.
int nearest_component(const Components& comps, std::span<const Point3f> points,
                      std::span<const Point3f> reference, double* distance = nullptr);

}  // namespace hullcap
