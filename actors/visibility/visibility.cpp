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
  const GridSpec& g = hull.spec();
  const int nx = g.nx, ny = g.ny, nz = g.nz;
  // Rows of the grid as aligned bit rows (row (y, z) = rw words), so the
  // 27-neighbourhood AND is word-parallel; outside the grid reads as empty.
  const int rw = (nx + 63) / 64;
  const auto rows = static_cast<std::size_t>(ny) * static_cast<std::size_t>(nz);
  std::vector<std::uint64_t> bits(rows * static_cast<std::size_t>(rw), 0);
  const auto& words = hull.words();
  for (std::size_t r = 0; r < rows; ++r) {
    const std::uint64_t first = r * static_cast<std::uint64_t>(nx);
    for (int k = 0; k < rw; ++k) {
      const std::uint64_t start = first + 64U * static_cast<unsigned>(k);
      const int n = std::min(64, nx - 64 * k);
      const std::size_t w = start >> 6;
      const unsigned sh = start & 63U;
      std::uint64_t v = words[w] >> sh;
      if (sh != 0 && w + 1 < words.size()) v |= words[w + 1] << (64U - sh);
      if (n < 64) v &= (std::uint64_t{1} << n) - 1;
      bits[r * static_cast<std::size_t>(rw) + static_cast<std::size_t>(k)] = v;
    }
  }
  const auto row = [&](int y, int z) -> const std::uint64_t* {
    if (y < 0 || z < 0 || y >= ny || z >= nz) return nullptr;
    return &bits[(static_cast<std::size_t>(z) * static_cast<std::size_t>(ny) +
                  static_cast<std::size_t>(y)) *
                 static_cast<std::size_t>(rw)];
  };
  std::vector<std::uint32_t> out;
  std::vector<std::uint64_t> acc(static_cast<std::size_t>(rw));
  for (int z = 0; z < nz; ++z) {
    for (int y = 0; y < ny; ++y) {
      const std::uint64_t* self = row(y, z);
      bool any = false;
      for (int k = 0; k < rw; ++k) any |= self[k] != 0;
      if (!any) continue;
      // acc = AND of the 9 rows around (y, z).
      for (int k = 0; k < rw; ++k) acc[static_cast<std::size_t>(k)] = self[k];
      for (int dz = -1; dz <= 1; ++dz) {
        for (int dy = -1; dy <= 1; ++dy) {
          const std::uint64_t* r = row(y + dy, z + dz);
          for (int k = 0; k < rw; ++k) acc[static_cast<std::size_t>(k)] &= r ? r[k] : 0;
        }
      }
      for (int k = 0; k < rw; ++k) {
        const std::uint64_t a = acc[static_cast<std::size_t>(k)];
        // Neighbours along x, carrying across word boundaries of the row.
        const std::uint64_t left_in =
            k > 0 ? acc[static_cast<std::size_t>(k - 1)] >> 63 : std::uint64_t{0};
        const std::uint64_t right_in =
            k + 1 < rw ? acc[static_cast<std::size_t>(k + 1)] << 63 : std::uint64_t{0};
        std::uint64_t interior = a & ((a << 1) | left_in) & ((a >> 1) | right_in);
        std::uint64_t surface = self[k] & ~interior;
        while (surface != 0) {
          const int b = std::countr_zero(surface);
          out.push_back(g.index(64 * k + b, y, z));
          surface &= surface - 1;
        }
      }
    }
  }
  return out;
}

}  // namespace hullcap
