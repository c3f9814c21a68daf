// The voxel grid over an axis-aligned world box, and bit-packed occupancy.
// Linear index = x + nx * (y + ny * z); voxel (x, y, z) has its centre at
// min + (x + 0.5, y + 0.5, z + 0.5) * voxel_size.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace hullcap {

struct GridSpec {
  Eigen::Vector3d min{-1.0, -1.0, 0.0};  // world metres
  Eigen::Vector3d max{1.0, 1.0, 2.2};    // world metres
  int nx = 128;
  int ny = 128;
  int nz = 128;

  // The default capture volume: 2 m x 2 m x 2.2 m, floor at z = 0, n^3 cells.
  static GridSpec default_volume(int n = 128);
  static GridSpec box(const Eigen::Vector3d& min, const Eigen::Vector3d& max, int nx, int ny,
                      int nz);

  [[nodiscard]] std::int64_t count() const { return static_cast<std::int64_t>(nx) * ny * nz; }
  [[nodiscard]] Eigen::Vector3d voxel_size() const {
    return (max - min).cwiseQuotient(Eigen::Vector3d(nx, ny, nz));
  }
  [[nodiscard]] std::uint32_t index(int x, int y, int z) const {
    return static_cast<std::uint32_t>(x + nx * (y + ny * z));
  }
  [[nodiscard]] Eigen::Vector3i coords(std::uint32_t i) const {
    const int x = static_cast<int>(i % static_cast<std::uint32_t>(nx));
    const std::uint32_t r = i / static_cast<std::uint32_t>(nx);
    return {x, static_cast<int>(r % static_cast<std::uint32_t>(ny)),
            static_cast<int>(r / static_cast<std::uint32_t>(ny))};
  }
  [[nodiscard]] Eigen::Vector3d centre(int x, int y, int z) const {
    return min + (Eigen::Vector3d(x, y, z).array() + 0.5).matrix().cwiseProduct(voxel_size());
  }
  [[nodiscard]] Eigen::Vector3d centre(std::uint32_t i) const {
    const Eigen::Vector3i c = coords(i);
    return centre(c.x(), c.y(), c.z());
  }
  // Voxel containing a world point, or false if outside the box.
  bool locate(const Eigen::Vector3d& world, Eigen::Vector3i* out) const;
  [[nodiscard]] bool inside(int x, int y, int z) const {
    return x >= 0 && y >= 0 && z >= 0 && x < nx && y < ny && z < nz;
  }
  // Throws hullcap::Error naming the field if the spec is unusable
  // (non-positive sizes, inverted box, more than max_voxels cells).
  void check(std::int64_t max_voxels = std::int64_t{1} << 31) const;
  bool operator==(const GridSpec&) const = default;
};

// Bit-packed occupancy of a grid, 64 voxels per word along the linear index.
class Occupancy {
 public:
  Occupancy() = default;
  explicit Occupancy(const GridSpec& spec);
  void reset(const GridSpec& spec);
  void clear();
  [[nodiscard]] const GridSpec& spec() const { return spec_; }
  [[nodiscard]] bool get(std::uint32_t i) const { return (words_[i >> 6] >> (i & 63)) & 1U; }
  [[nodiscard]] bool get(int x, int y, int z) const { return get(spec_.index(x, y, z)); }
  void set(std::uint32_t i, bool on = true) {
    const std::uint64_t bit = std::uint64_t{1} << (i & 63);
    if (on) {
      words_[i >> 6] |= bit;
    } else {
      words_[i >> 6] &= ~bit;
    }
  }
  void set(int x, int y, int z, bool on = true) { set(spec_.index(x, y, z), on); }
  [[nodiscard]] std::int64_t count() const;
  // Linear indices of the occupied voxels, ascending.
  [[nodiscard]] std::vector<std::uint32_t> indices() const;
  [[nodiscard]] std::vector<std::uint64_t>& words() { return words_; }
  [[nodiscard]] const std::vector<std::uint64_t>& words() const { return words_; }
  bool operator==(const Occupancy& o) const { return spec_ == o.spec_ && words_ == o.words_; }

 private:
  GridSpec spec_;
  std::vector<std::uint64_t> words_;
};

}  // namespace hullcap
