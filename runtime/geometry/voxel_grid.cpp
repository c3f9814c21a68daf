#include "runtime/geometry/voxel_grid.hpp"

#include "runtime/core/error.hpp"

#include <bit>
#include <cmath>

namespace hullcap {

GridSpec GridSpec::default_volume(int n) {
  return box({-1.0, -1.0, 0.0}, {1.0, 1.0, 2.2}, n, n, n);
}

GridSpec GridSpec::box(const Eigen::Vector3d& min, const Eigen::Vector3d& max, int nx, int ny,
                       int nz) {
  GridSpec g;
  g.min = min;
  g.max = max;
  g.nx = nx;
  g.ny = ny;
  g.nz = nz;
  return g;
}

bool GridSpec::locate(const Eigen::Vector3d& world, Eigen::Vector3i* out) const {
  const Eigen::Vector3d f = (world - min).cwiseQuotient(voxel_size());
  const Eigen::Vector3i c(static_cast<int>(std::floor(f.x())), static_cast<int>(std::floor(f.y())),
                          static_cast<int>(std::floor(f.z())));
  if (!inside(c.x(), c.y(), c.z())) return false;
  if (out != nullptr) *out = c;
  return true;
}

void GridSpec::check(std::int64_t max_voxels) const {
  if (nx <= 0 || ny <= 0 || nz <= 0) {
    throw Error(fmt::format("voxel grid: resolution {}x{}x{} must be positive", nx, ny, nz));
  }
  if (!min.allFinite() || !max.allFinite() || (max - min).minCoeff() <= 0) {
    throw Error("voxel grid: box max must exceed min on every axis");
  }
  if (count() > max_voxels) {
    throw Error(fmt::format("voxel grid: {}x{}x{} = {} voxels exceeds the limit of {}", nx, ny, nz,
                            count(), max_voxels));
  }
}

Occupancy::Occupancy(const GridSpec& spec) { reset(spec); }

void Occupancy::reset(const GridSpec& spec) {
  spec_ = spec;
  words_.assign(static_cast<std::size_t>((spec.count() + 63) / 64), 0);
}

void Occupancy::clear() { std::fill(words_.begin(), words_.end(), 0); }

std::int64_t Occupancy::count() const {
  std::int64_t n = 0;
  for (std::uint64_t w : words_) n += std::popcount(w);
  return n;
}

std::vector<std::uint32_t> Occupancy::indices() const {
  std::vector<std::uint32_t> out;
  out.reserve(static_cast<std::size_t>(count()));
  for (std::size_t w = 0; w < words_.size(); ++w) {
    std::uint64_t bits = words_[w];
    while (bits != 0) {
      const int b = std::countr_zero(bits);
      out.push_back(static_cast<std::uint32_t>(w * 64 + static_cast<std::size_t>(b)));
      bits &= bits - 1;
    }
  }
  return out;
}

}  // namespace hullcap
