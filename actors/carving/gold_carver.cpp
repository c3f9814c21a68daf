#include "actors/carving/gold_carver.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <cmath>

namespace hullcap {

bool centre_in_mask(const Camera& camera, const cv::Mat& mask, const Eigen::Vector3d& world) {
  const std::optional<Eigen::Vector2d> p = camera.project(world);
  if (!p) return false;
  const double fu = std::floor(p->x() + 0.5);
  const double fv = std::floor(p->y() + 0.5);
  // Compare in double first: a far-off projection must not overflow an int.
  if (!(fu >= 0.0 && fv >= 0.0 && fu < camera.width && fv < camera.height)) return false;
  return mask.at<std::uint8_t>(static_cast<int>(fv), static_cast<int>(fu)) != 0;
}

GoldCarver::GoldCarver(const CarveOptions& options) : options_(options) { options_.check(); }

void GoldCarver::carve(const Rig& rig, const std::vector<cv::Mat>& masks, Occupancy& out) {
  check_carve_inputs(rig, masks);
  const GridSpec& g = options_.grid;
  out.reset(g);
  // Each z-slice owns whole 64-bit words only when nx * ny is a multiple of 64;
  // otherwise slices share a word, so slices write through their own row
  // bitmaps and are merged serially.
  std::vector<std::vector<std::uint8_t>> slices(static_cast<std::size_t>(g.nz));
  auto body = [&](const tbb::blocked_range<int>& r) {
    for (int z = r.begin(); z != r.end(); ++z) {
      auto& s = slices[static_cast<std::size_t>(z)];
      s.assign(static_cast<std::size_t>(g.nx) * static_cast<std::size_t>(g.ny), 0);
      for (int y = 0; y < g.ny; ++y) {
        for (int x = 0; x < g.nx; ++x) {
          const Eigen::Vector3d c = g.centre(x, y, z);
          bool keep = true;
          for (int i = 0; i < rig.size() && keep; ++i) {
            keep = centre_in_mask(rig.cameras[static_cast<std::size_t>(i)],
                                  masks[static_cast<std::size_t>(i)], c);
          }
          s[static_cast<std::size_t>(x + g.nx * y)] = keep ? 1 : 0;
        }
      }
    }
  };
  if (options_.threads > 0) {
    tbb::task_arena arena(options_.threads);
    arena.execute([&] { tbb::parallel_for(tbb::blocked_range<int>(0, g.nz), body); });
  } else {
    tbb::parallel_for(tbb::blocked_range<int>(0, g.nz), body);
  }
  for (int z = 0; z < g.nz; ++z) {
    const auto& s = slices[static_cast<std::size_t>(z)];
    for (int y = 0; y < g.ny; ++y) {
      for (int x = 0; x < g.nx; ++x) {
        if (s[static_cast<std::size_t>(x + g.nx * y)] != 0) out.set(x, y, z);
      }
    }
  }
}

}  // namespace hullcap
