#include "actors/visibility/cpu_visibility.hpp"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>

namespace hullcap {

namespace {

constexpr std::uint64_t kEmptyPixel = ~std::uint64_t{0};
constexpr std::int32_t kNoPixel = -1;

void check_skin_masks(const Rig& rig, const std::vector<cv::Mat>& skin_masks) {
  if (skin_masks.empty()) return;
  if (static_cast<int>(skin_masks.size()) != rig.size()) {
    throw Error(
        fmt::format("visibility: {} skin masks for a rig of {} cameras (one per camera, "
                    "or none)",
                    skin_masks.size(), rig.size()));
  }
  for (int i = 0; i < rig.size(); ++i) {
    const Camera& cam = rig.cameras[static_cast<std::size_t>(i)];
    const cv::Mat& m = skin_masks[static_cast<std::size_t>(i)];
    if (m.type() != CV_8UC1 || m.cols != cam.width || m.rows != cam.height) {
      throw Error(
          fmt::format("visibility: skin mask {} ({}) must be CV_8UC1 {}x{}, got type {} "
                      "{}x{}",
                      i, cam.name, cam.width, cam.height, m.type(), m.cols, m.rows));
    }
  }
}

}  // namespace

struct CpuVisibility::Impl {
  std::unique_ptr<tbb::task_arena> arena;
  std::vector<Eigen::Vector3d> centres;            // of the surface voxels, world metres
  std::vector<std::vector<std::uint64_t>> buffer;  // per camera: (depth bits << 32) | surface id
  std::vector<cv::Size> buffer_size;               // per camera: item-buffer size, pixels
  std::vector<std::vector<std::uint8_t>> seen;     // per camera, per surface voxel
  std::vector<std::vector<std::int32_t>> pixel;    // per camera, per surface voxel: v * w + u
};

CpuVisibility::CpuVisibility(const VisibilityOptions& options)
    : options_(options), impl_(std::make_unique<Impl>()) {
  options_.check();
  if (options_.threads > 0) impl_->arena = std::make_unique<tbb::task_arena>(options_.threads);
}

CpuVisibility::~CpuVisibility() = default;

void CpuVisibility::compute(const Rig& rig, const Occupancy& hull,
                            const std::vector<cv::Mat>& skin_masks, ReconstructionSets& out) {
  check_skin_masks(rig, skin_masks);
  const GridSpec& g = hull.spec();
  const auto ncam = static_cast<std::size_t>(rig.size());
  out.grid = g;
  out.hull = hull;
  out.surface = surface_voxels(hull);
  out.visible.clear();
  out.skin.clear();
  out.seen_by.assign(ncam, {});
  out.empty = out.surface.empty();
  if (out.empty) return;

  Impl& m = *impl_;
  const std::size_t ns = out.surface.size();
  m.centres.resize(ns);
  for (std::size_t s = 0; s < ns; ++s) m.centres[s] = g.centre(out.surface[s]);
  m.buffer.resize(ncam);
  m.buffer_size.resize(ncam);
  m.seen.resize(ncam);
  m.pixel.resize(ncam);
  const double diagonal = g.voxel_size().norm();
  const int ds = options_.downsample;

  auto render = [&](std::size_t c) {
    const Camera& cam = rig.cameras[c];
    const int bw = (cam.width + ds - 1) / ds, bh = (cam.height + ds - 1) / ds;
    auto& buf = m.buffer[c];
    // Buffers stay allocated and empty between frames: only the rectangle
    // written is read back and cleared, not the whole image.
    if (m.buffer_size[c] != cv::Size(bw, bh)) {
      buf.assign(static_cast<std::size_t>(bw) * static_cast<std::size_t>(bh), kEmptyPixel);
      m.buffer_size[c] = cv::Size(bw, bh);
    }
    int rx0 = bw, ry0 = bh, rx1 = -1, ry1 = -1;
    auto& seen = m.seen[c];
    seen.assign(ns, 0);
    auto& pix = m.pixel[c];
    pix.resize(ns);
    const Eigen::Matrix3d& R = cam.R;
    const double fx = cam.K(0, 0), skew = cam.K(0, 1), cx = cam.K(0, 2), fy = cam.K(1, 1),
                 cy = cam.K(1, 2);
    const bool distorted = cam.has_distortion();
    const double half = 0.5 * options_.footprint_scale * diagonal;
    for (std::size_t s = 0; s < ns; ++s) {
      const Eigen::Vector3d p = R * m.centres[s] + cam.t;
      pix[s] = kNoPixel;
      if (p.z() <= 1e-9) continue;
      Eigen::Vector2d n(p.x() / p.z(), p.y() / p.z());
      if (distorted) n = cam.distort(n);
      const double u = fx * n.x() + skew * n.y() + cx;
      const double v = fy * n.y() + cy;
      if (!std::isfinite(u) || !std::isfinite(v)) continue;
      const double fu = std::floor(u + 0.5), fv = std::floor(v + 0.5);
      if (fu >= 0 && fv >= 0 && fu < cam.width && fv < cam.height) {
        pix[s] = static_cast<std::int32_t>(fv) * cam.width + static_cast<std::int32_t>(fu);
      }
      // Square footprint in item-buffer pixels (centres at integers).
      const double ub = (u + 0.5) / ds - 0.5, vb = (v + 0.5) / ds - 0.5;
      const double ru = half * fx / (p.z() * ds), rv = half * fy / (p.z() * ds);
      const double x0 = std::max(0.0, std::floor(ub - ru + 0.5));
      const double x1 = std::min(bw - 1.0, std::floor(ub + ru + 0.5));
      const double y0 = std::max(0.0, std::floor(vb - rv + 0.5));
      const double y1 = std::min(bh - 1.0, std::floor(vb + rv + 0.5));
      if (x0 > x1 || y0 > y1) continue;
      rx0 = std::min(rx0, static_cast<int>(x0));
      rx1 = std::max(rx1, static_cast<int>(x1));
      ry0 = std::min(ry0, static_cast<int>(y0));
      ry1 = std::max(ry1, static_cast<int>(y1));
      const auto depth = std::bit_cast<std::uint32_t>(static_cast<float>(p.z()));
      const std::uint64_t key = (std::uint64_t{depth} << 32) | static_cast<std::uint64_t>(s);
      for (int y = static_cast<int>(y0); y <= static_cast<int>(y1); ++y) {
        std::uint64_t* row = &buf[static_cast<std::size_t>(y) * static_cast<std::size_t>(bw)];
        for (int x = static_cast<int>(x0); x <= static_cast<int>(x1); ++x) {
          row[x] = std::min(row[x], key);
        }
      }
    }
    for (int y = ry0; y <= ry1; ++y) {
      std::uint64_t* row = &buf[static_cast<std::size_t>(y) * static_cast<std::size_t>(bw)];
      for (int x = rx0; x <= rx1; ++x) {
        const std::uint64_t key = row[x];
        if (key != kEmptyPixel) seen[key & 0xffffffffU] = 1;
        row[x] = kEmptyPixel;
      }
    }
  };
  auto run = [&] { tbb::parallel_for(std::size_t{0}, ncam, render); };
  if (m.arena) {
    m.arena->execute(run);
  } else {
    run();
  }

  const bool with_skin = !skin_masks.empty();
  for (std::size_t s = 0; s < ns; ++s) {
    bool any = false;
    bool skin = true;
    for (std::size_t c = 0; c < ncam; ++c) {
      if (m.seen[c][s] == 0) continue;
      any = true;
      out.seen_by[c].push_back(out.surface[s]);
      if (with_skin) {
        const std::int32_t p = m.pixel[c][s];
        const int w = rig.cameras[c].width;
        skin = skin && p != kNoPixel && skin_masks[c].at<std::uint8_t>(p / w, p % w) != 0;
      }
    }
    if (!any) continue;
    out.visible.push_back(out.surface[s]);
    if (with_skin && skin) out.skin.push_back(out.surface[s]);
  }
}

}  // namespace hullcap
