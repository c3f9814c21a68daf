#include "actors/visibility/visibility.hpp"

#include "actors/visibility/cpu_visibility.hpp"

#if defined(HULLCAP_HAVE_EGL) && __has_include("actors/visibility/egl/egl_visibility.hpp")
#include "actors/visibility/egl/egl_visibility.hpp"
#define HULLCAP_VISIBILITY_EGL 1
#endif

#include <algorithm>
#include <bit>

namespace hullcap {

void VisibilityOptions::check() const {
  if (downsample < 1 || downsample > 8) {
    throw Error(fmt::format("visibility: 'downsample' must be 1..8, got {}", downsample));
  }
  if (!(footprint_scale >= 0.5 && footprint_scale <= 4.0)) {
    throw Error(
        fmt::format("visibility: 'footprint_scale' must be in [0.5, 4], got {}", footprint_scale));
  }
  if (threads < 0) {
    throw Error(
        fmt::format("visibility: 'threads' must be >= 0 (0 = TBB default), got {}", threads));
  }
}

Expected<std::unique_ptr<Visibility>> Visibility::create(const VisibilityOptions& options) {
  options.check();
  switch (options.backend) {
    case VisibilityBackend::kCpu:
      return std::unique_ptr<Visibility>(std::make_unique<CpuVisibility>(options));
    case VisibilityBackend::kEgl:
#if defined(HULLCAP_VISIBILITY_EGL)
      return create_egl_visibility(options);
#else
      return Expected<std::unique_ptr<Visibility>>::failure(
          "visibility backend 'egl': this hullcap was built without EGL visibility; use cpu");
#endif
  }
  throw Error("visibility: unknown backend");
}

VisibilityBackend parse_visibility_backend(const std::string& name) {
  if (name == "cpu") return VisibilityBackend::kCpu;
  if (name == "egl") return VisibilityBackend::kEgl;
  throw Error(fmt::format("visibility backend '{}': expected cpu or egl", name));
}

std::string to_string(VisibilityBackend backend) {
  return backend == VisibilityBackend::kCpu ? "cpu" : "egl";
}

std::vector<std::uint32_t> surface_voxels(const Occupancy& hull) {
  std::vector<std::uint32_t> out;
  surface_voxels(hull, out);
  return out;
}

void surface_voxels(const Occupancy& hull, std::vector<std::uint32_t>& out) {
  out.clear();
  const GridSpec& g = hull.spec();
  const int nx = g.nx, ny = g.ny, nz = g.nz;
  // Rows of the grid as aligned bit rows (row (y, z) = rw words), so the
  // 27-neighbourhood AND is word-parallel. When nx is a multiple of 64 the
  // occupancy's words are those rows already; otherwise they are copied.
  const auto rw = static_cast<std::size_t>((nx + 63) / 64);
  const auto rows = static_cast<std::size_t>(ny) * static_cast<std::size_t>(nz);
  const auto& words = hull.words();
  const std::uint64_t* bits = words.data();
  std::vector<std::uint64_t> copy;
  if (nx % 64 != 0 || words.size() != rows * rw) {
    copy.assign(rows * rw, 0);
    for (std::size_t r = 0; r < rows; ++r) {
      const std::uint64_t first = r * static_cast<std::uint64_t>(nx);
      for (std::size_t k = 0; k < rw; ++k) {
        const std::uint64_t start = first + 64U * k;
        const int n = std::min(64, nx - 64 * static_cast<int>(k));
        const std::size_t w = start >> 6;
        const unsigned sh = start & 63U;
        std::uint64_t v = words[w] >> sh;
        if (sh != 0 && w + 1 < words.size()) v |= words[w + 1] << (64U - sh);
        if (n < 64) v &= (std::uint64_t{1} << n) - 1;
        copy[r * rw + k] = v;
      }
    }
    bits = copy.data();
  }
  const std::size_t plane = static_cast<std::size_t>(ny) * rw;
  std::vector<std::uint64_t> acc(rw);
  for (int z = 0; z < nz; ++z) {
    for (int y = 0; y < ny; ++y) {
      const std::uint64_t* self =
          bits + (static_cast<std::size_t>(z) * static_cast<std::size_t>(ny) +
                  static_cast<std::size_t>(y)) *
                     rw;
      bool any = false;
      for (std::size_t k = 0; k < rw; ++k) any |= self[k] != 0;
      if (!any) continue;
      // acc = AND of the 9 rows around (y, z); a row outside the grid is
      // empty, so on the grid's border every voxel is on the surface.
      const bool inner = y > 0 && z > 0 && y + 1 < ny && z + 1 < nz;
      for (std::size_t k = 0; k < rw; ++k) {
        std::uint64_t a = 0;
        if (inner) {
          const std::uint64_t* r = self + k - plane - rw;
          a = r[0] & r[rw] & r[2 * rw];
          r += plane;
          a &= r[0] & r[rw] & r[2 * rw];
          r += plane;
          a &= r[0] & r[rw] & r[2 * rw];
        }
        acc[k] = a;
      }
      const std::uint32_t row_index = g.index(0, y, z);
      for (std::size_t k = 0; k < rw; ++k) {
        const std::uint64_t a = acc[k];
        // Neighbours along x, carrying across word boundaries of the row.
        const std::uint64_t left_in = k > 0 ? acc[k - 1] >> 63 : std::uint64_t{0};
        const std::uint64_t right_in = k + 1 < rw ? acc[k + 1] << 63 : std::uint64_t{0};
        const std::uint64_t interior = a & ((a << 1) | left_in) & ((a >> 1) | right_in);
        std::uint64_t surface = self[k] & ~interior;
        const auto first = row_index + 64U * static_cast<std::uint32_t>(k);
        while (surface != 0) {
          out.push_back(first + static_cast<std::uint32_t>(std::countr_zero(surface)));
          surface &= surface - 1;
        }
      }
    }
  }
}

}  // namespace hullcap
