#include "runtime/voxelset/components.hpp"

#include "runtime/core/error.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace hullcap {
namespace {
constexpr std::uint32_t kUnvisited = std::numeric_limits<std::uint32_t>::max();
}  // namespace

void Components::ids(std::size_t k, VoxelSpan labelled, VoxelIds& out) const {
  out.clear();
  for (std::uint32_t pos : component(k)) out.push_back(labelled[pos]);
  std::sort(out.begin(), out.end());
}

void ComponentLabeler::prepare(const GridSpec& grid) {
  if (ready_ && grid == grid_) return;
  grid.check();
  grid_ = grid;
  stamp_.assign(static_cast<std::size_t>(grid.count()), 0);
  slot_.assign(static_cast<std::size_t>(grid.count()), 0);
  epoch_ = 0;
  ready_ = true;
}

void ComponentLabeler::label(const GridSpec& grid, VoxelSpan ids, Components& out,
                             std::size_t min_size) {
  prepare(grid);
  out.members.clear();
  out.offsets.assign(1, 0);
  if (ids.empty()) return;
  // A new epoch invalidates every stamp at once instead of clearing the volume.
  if (++epoch_ == 0) {
    std::fill(stamp_.begin(), stamp_.end(), 0);
    epoch_ = 1;
  }
  const auto n = static_cast<std::uint32_t>(ids.size());
  for (std::uint32_t k = 0; k < n; ++k) {
    HULLCAP_CHECK(ids[k] < stamp_.size(), "voxel id {} outside the {}-voxel grid", ids[k],
                  stamp_.size());
    stamp_[ids[k]] = epoch_;
    slot_[ids[k]] = k;
  }
  label_.assign(n, kUnvisited);
  sizes_.clear();
  first_.clear();
  const int nx = grid.nx;
  const int ny = grid.ny;
  const int nz = grid.nz;
  const std::int64_t sy = nx;
  const std::int64_t sz = static_cast<std::int64_t>(nx) * ny;
  std::uint32_t next = 0;
  for (std::uint32_t seed = 0; seed < n; ++seed) {
    if (label_[seed] != kUnvisited) continue;
    const std::uint32_t comp = next++;
    std::uint32_t size = 0;
    stack_.clear();
    stack_.push_back(seed);
    label_[seed] = comp;
    while (!stack_.empty()) {
      const std::uint32_t pos = stack_.back();
      stack_.pop_back();
      ++size;
      const std::uint32_t id = ids[pos];
      const Eigen::Vector3i c = grid.coords(id);
      const int x0 = std::max(c.x() - 1, 0);
      const int x1 = std::min(c.x() + 1, nx - 1);
      const int y0 = std::max(c.y() - 1, 0);
      const int y1 = std::min(c.y() + 1, ny - 1);
      const int z0 = std::max(c.z() - 1, 0);
      const int z1 = std::min(c.z() + 1, nz - 1);
      for (int z = z0; z <= z1; ++z) {
        for (int y = y0; y <= y1; ++y) {
          const std::int64_t row = z * sz + y * sy;
          for (int x = x0; x <= x1; ++x) {
            const auto nb = static_cast<std::uint32_t>(row + x);
            if (stamp_[nb] != epoch_) continue;
            const std::uint32_t p = slot_[nb];
            if (label_[p] != kUnvisited) continue;
            label_[p] = comp;
            stack_.push_back(p);
          }
        }
      }
    }
    sizes_.push_back(size);
    first_.push_back(seed);
  }
  // Order components by size (largest first), then by first member.
  order_.resize(next);
  std::iota(order_.begin(), order_.end(), 0U);
  std::sort(order_.begin(), order_.end(), [&](std::uint32_t a, std::uint32_t b) {
    return sizes_[a] != sizes_[b] ? sizes_[a] > sizes_[b] : first_[a] < first_[b];
  });
  // first_ is reused as the output slot of each kept component (kUnvisited = dropped).
  std::uint32_t total = 0;
  for (std::uint32_t k = 0; k < next; ++k) {
    const std::uint32_t c = order_[k];
    if (sizes_[c] < min_size) {
      first_[c] = kUnvisited;
      continue;
    }
    first_[c] = total;
    total += sizes_[c];
    out.offsets.push_back(total);
  }
  out.members.resize(total);
  // Fill positions in ascending order so each component's members stay sorted.
  for (std::uint32_t p = 0; p < n; ++p) {
    std::uint32_t& slot = first_[label_[p]];
    if (slot == kUnvisited) continue;
    out.members[slot++] = p;
  }
}

int nearest_component(const Components& comps, std::span<const Point3f> points,
                      const Eigen::Vector3d& p, double* distance) {
  int best = -1;
  float best_d = std::numeric_limits<float>::max();
  const Point3f q = p.cast<float>();
  for (std::size_t k = 0; k < comps.count(); ++k) {
    for (std::uint32_t pos : comps.component(k)) {
      const float d = (points[pos] - q).squaredNorm();
      if (d < best_d) {
        best_d = d;
        best = static_cast<int>(k);
      }
    }
  }
  if (distance != nullptr) *distance = best < 0 ? 0.0 : std::sqrt(static_cast<double>(best_d));
  return best;
}

int nearest_component(const Components& comps, std::span<const Point3f> points,
                      std::span<const Point3f> reference, double* distance) {
  int best = -1;
  float best_d = std::numeric_limits<float>::max();
  if (reference.empty()) return -1;
  for (std::size_t k = 0; k < comps.count(); ++k) {
    for (std::uint32_t pos : comps.component(k)) {
      for (const Point3f& r : reference) {
        const float d = (points[pos] - r).squaredNorm();
        if (d < best_d) {
          best_d = d;
          best = static_cast<int>(k);
        }
      }
    }
  }
  if (distance != nullptr) *distance = best < 0 ? 0.0 : std::sqrt(static_cast<double>(best_d));
  return best;
}

}  // namespace hullcap
