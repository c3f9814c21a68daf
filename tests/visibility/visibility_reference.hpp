// The CPU item buffer written plainly, serially, one voxel and one pixel at a
// time (the implementation before the batched AVX2 splat): CpuVisibility must
// give exactly these sets.
#pragma once

#include "actors/visibility/visibility.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <vector>

namespace hullcap::testing {

// Occupied voxels with fewer than 26 occupied neighbours (outside the grid is
// empty), ascending, by counting them.
inline std::vector<std::uint32_t> surface_brute_force(const Occupancy& o) {
  const GridSpec& g = o.spec();
  std::vector<std::uint32_t> out;
  for (int z = 0; z < g.nz; ++z) {
    for (int y = 0; y < g.ny; ++y) {
      for (int x = 0; x < g.nx; ++x) {
        if (!o.get(x, y, z)) continue;
        int n = 0;
        for (int dz = -1; dz <= 1; ++dz) {
          for (int dy = -1; dy <= 1; ++dy) {
            for (int dx = -1; dx <= 1; ++dx) {
              if ((dx | dy | dz) == 0) continue;
              if (g.inside(x + dx, y + dy, z + dz) && o.get(x + dx, y + dy, z + dz)) ++n;
            }
          }
        }
        if (n < 26) out.push_back(g.index(x, y, z));
      }
    }
  }
  return out;
}

inline ReconstructionSets reference_visibility(const VisibilityOptions& options, const Rig& rig,
                                               const Occupancy& hull,
                                               const std::vector<cv::Mat>& skin_masks) {
  constexpr std::uint64_t kEmpty = ~std::uint64_t{0};
  constexpr std::int32_t kNone = -1;
  const GridSpec& g = hull.spec();
  const auto ncam = static_cast<std::size_t>(rig.size());
  ReconstructionSets out;
  out.grid = g;
  out.hull = hull;
  out.surface = surface_brute_force(hull);
  out.seen_by.assign(ncam, {});
  out.empty = out.surface.empty();
  if (out.empty) return out;
  const std::size_t ns = out.surface.size();
  std::vector<Eigen::Vector3d> centres(ns);
  for (std::size_t s = 0; s < ns; ++s) centres[s] = g.centre(out.surface[s]);
  std::vector<std::vector<std::uint8_t>> seen(ncam, std::vector<std::uint8_t>(ns, 0));
  std::vector<std::vector<std::int32_t>> pixel(ncam, std::vector<std::int32_t>(ns, kNone));
  const double diagonal = g.voxel_size().norm();
  const int ds = options.downsample;
  for (std::size_t c = 0; c < ncam; ++c) {
    const Camera& cam = rig.cameras[c];
    const int bw = (cam.width + ds - 1) / ds, bh = (cam.height + ds - 1) / ds;
    std::vector<std::uint64_t> buf(static_cast<std::size_t>(bw) * static_cast<std::size_t>(bh),
                                   kEmpty);
    const double fx = cam.K(0, 0), skew = cam.K(0, 1), cx = cam.K(0, 2), fy = cam.K(1, 1),
                 cy = cam.K(1, 2);
    const double half = 0.5 * options.footprint_scale * diagonal;
    for (std::size_t s = 0; s < ns; ++s) {
      const Eigen::Vector3d p = cam.R * centres[s] + cam.t;
      if (p.z() <= 1e-9) continue;
      Eigen::Vector2d n(p.x() / p.z(), p.y() / p.z());
      if (cam.has_distortion()) n = cam.distort(n);
      const double u = fx * n.x() + skew * n.y() + cx;
      const double v = fy * n.y() + cy;
      if (!std::isfinite(u) || !std::isfinite(v)) continue;
      const double fu = std::floor(u + 0.5), fv = std::floor(v + 0.5);
      if (fu >= 0 && fv >= 0 && fu < cam.width && fv < cam.height) {
        pixel[c][s] = static_cast<std::int32_t>(fv) * cam.width + static_cast<std::int32_t>(fu);
      }
      const double ub = (u + 0.5) / ds - 0.5, vb = (v + 0.5) / ds - 0.5;
      const double ru = half * fx / (p.z() * ds), rv = half * fy / (p.z() * ds);
      const double x0 = std::max(0.0, std::floor(ub - ru + 0.5));
      const double x1 = std::min(bw - 1.0, std::floor(ub + ru + 0.5));
      const double y0 = std::max(0.0, std::floor(vb - rv + 0.5));
      const double y1 = std::min(bh - 1.0, std::floor(vb + rv + 0.5));
      if (x0 > x1 || y0 > y1) continue;
      const auto depth = std::bit_cast<std::uint32_t>(static_cast<float>(p.z()));
      const std::uint64_t key = (std::uint64_t{depth} << 32) | static_cast<std::uint64_t>(s);
      for (int y = static_cast<int>(y0); y <= static_cast<int>(y1); ++y) {
        for (int x = static_cast<int>(x0); x <= static_cast<int>(x1); ++x) {
          std::uint64_t& px = buf[static_cast<std::size_t>(y) * static_cast<std::size_t>(bw) +
                                  static_cast<std::size_t>(x)];
          px = std::min(px, key);
        }
      }
    }
    for (const std::uint64_t key : buf) {
      if (key != kEmpty) seen[c][key & 0xffffffffU] = 1;
    }
  }
  const bool with_skin = !skin_masks.empty();
  for (std::size_t s = 0; s < ns; ++s) {
    bool any = false;
    bool skin = true;
    for (std::size_t c = 0; c < ncam; ++c) {
      if (seen[c][s] == 0) continue;
      any = true;
      out.seen_by[c].push_back(out.surface[s]);
      if (with_skin) {
        const std::int32_t p = pixel[c][s];
        const int w = rig.cameras[c].width;
        skin = skin && p != kNone && skin_masks[c].at<std::uint8_t>(p / w, p % w) != 0;
      }
    }
    if (!any) continue;
    out.visible.push_back(out.surface[s]);
    if (with_skin && skin) out.skin.push_back(out.surface[s]);
  }
  return out;
}

}  // namespace hullcap::testing
