#include "actors/carving/cpu_carver.hpp"

#include "actors/carving/gold_carver.hpp"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <limits>

namespace hullcap {

namespace {

// Leaves are blocks of at most kLeaf^3 voxels, tested voxel by voxel.
constexpr int kLeaf = 4;
// A camera-space depth at or below this goes to gold's arithmetic (gold
// rejects z <= 1e-9); a box whose corners reach it is never decided whole.
constexpr double kMinDepth = 1e-6;
// A leaf projection this close to a rounding boundary (pixels) is recomputed
// exactly. The fast and gold arithmetics differ by ~1e-12 px.
constexpr double kRoundingEps = 1e-7;
// Beyond this squared normalised radius the distortion polynomial can amplify
// rounding, so leaves use gold's arithmetic there.
constexpr double kMaxFastR2 = 4.0;

struct Interval {
  double lo;
  double hi;
};

Interval operator+(Interval a, Interval b) { return {a.lo + b.lo, a.hi + b.hi}; }
Interval operator*(Interval a, Interval b) {
  const double p0 = a.lo * b.lo, p1 = a.lo * b.hi, p2 = a.hi * b.lo, p3 = a.hi * b.hi;
  return {std::min({p0, p1, p2, p3}), std::max({p0, p1, p2, p3})};
}
Interval scale(double k, Interval a) {
  return k >= 0 ? Interval{k * a.lo, k * a.hi} : Interval{k * a.hi, k * a.lo};
}
Interval square(Interval a) {
  const double l = a.lo * a.lo, h = a.hi * a.hi;
  if (a.lo <= 0 && a.hi >= 0) return {0.0, std::max(l, h)};
  return {std::min(l, h), std::max(l, h)};
}

struct CamParams {
  std::array<double, 9> r;  // cam_from_world rotation, row-major
  std::array<double, 3> t;  // cam_from_world translation, metres
  double fx, skew, cx, fy, cy;
  double k1, k2, p1, p2, k3;
  bool distorted;
  int width, height;
};

CamParams make_params(const Camera& cam) {
  CamParams p{};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) p.r[static_cast<std::size_t>(3 * i + j)] = cam.R(i, j);
    p.t[static_cast<std::size_t>(i)] = cam.t(i);
  }
  p.fx = cam.K(0, 0);
  p.skew = cam.K(0, 1);
  p.cx = cam.K(0, 2);
  p.fy = cam.K(1, 1);
  p.cy = cam.K(1, 2);
  p.k1 = cam.dist[0];
  p.k2 = cam.dist[1];
  p.p1 = cam.dist[2];
  p.p2 = cam.dist[3];
  p.k3 = cam.dist[4];
  p.distorted = cam.has_distortion();
  p.width = cam.width;
  p.height = cam.height;
  return p;
}

enum class Verdict { kOutside, kInside, kMixed };

// Bounds, in camera p's image, the round-half-up pixels of every point of the
// world box [lo, hi] and classifies the box against the mask summary.
Verdict classify(const CamParams& p, const MaskTiles& tiles, const Eigen::Vector3d& lo,
                 const Eigen::Vector3d& hi) {
  double xmin = std::numeric_limits<double>::infinity(), xmax = -xmin;
  double ymin = xmin, ymax = -xmin;
  for (int c = 0; c < 8; ++c) {
    const double X = (c & 1) != 0 ? hi.x() : lo.x();
    const double Y = (c & 2) != 0 ? hi.y() : lo.y();
    const double Z = (c & 4) != 0 ? hi.z() : lo.z();
    const double cz = p.r[6] * X + p.r[7] * Y + p.r[8] * Z + p.t[2];
    // Depth is linear over the box: all corners in front => the whole box is.
    if (cz <= kMinDepth) return Verdict::kMixed;
    const double cx = p.r[0] * X + p.r[1] * Y + p.r[2] * Z + p.t[0];
    const double cy = p.r[3] * X + p.r[4] * Y + p.r[5] * Z + p.t[1];
    const double xn = cx / cz, yn = cy / cz;
    xmin = std::min(xmin, xn);
    xmax = std::max(xmax, xn);
    ymin = std::min(ymin, yn);
    ymax = std::max(ymax, yn);
  }
  // A box in front of the camera projects to the convex hull of its corners,
  // so [xmin, xmax] x [ymin, ymax] bounds the normalised coordinates.
  Interval x{xmin, xmax};
  Interval y{ymin, ymax};
  if (p.distorted) {
    const Interval x2 = square(x), y2 = square(y);
    const Interval r2 = x2 + y2;
    const Interval radial =
        Interval{1.0, 1.0} +
        r2 * (Interval{p.k1, p.k1} + r2 * (Interval{p.k2, p.k2} + scale(p.k3, r2)));
    const Interval xy = x * y;
    const Interval xd = x * radial + scale(2.0 * p.p1, xy) + scale(p.p2, r2 + scale(2.0, x2));
    const Interval yd = y * radial + scale(p.p1, r2 + scale(2.0, y2)) + scale(2.0 * p.p2, xy);
    x = xd;
    y = yd;
  }
  Interval u = scale(p.fx, x) + scale(p.skew, y) + Interval{p.cx, p.cx};
  Interval v = scale(p.fy, y) + Interval{p.cy, p.cy};
  // Pad for the rounding differences between this bound and gold's arithmetic.
  const auto pad = [](Interval& i) {
    const double e = 1e-6 + 1e-9 * std::max(std::abs(i.lo), std::abs(i.hi));
    i.lo -= e;
    i.hi += e;
  };
  pad(u);
  pad(v);
  const double pu0 = std::floor(u.lo + 0.5), pu1 = std::floor(u.hi + 0.5);
  const double pv0 = std::floor(v.lo + 0.5), pv1 = std::floor(v.hi + 0.5);
  if (!(pu1 >= 0.0 && pv1 >= 0.0 && pu0 < p.width && pv0 < p.height)) return Verdict::kOutside;
  const int x0 = pu0 < 0 ? 0 : static_cast<int>(pu0);
  const int y0 = pv0 < 0 ? 0 : static_cast<int>(pv0);
  const int x1 = pu1 >= p.width ? p.width - 1 : static_cast<int>(pu1);
  const int y1 = pv1 >= p.height ? p.height - 1 : static_cast<int>(pv1);
  // Pixels outside the image carve, so only the part inside has to be empty.
  if (tiles.none(x0, y0, x1, y1)) return Verdict::kOutside;
  const bool in_image = pu0 >= 0.0 && pv0 >= 0.0 && pu1 < p.width && pv1 < p.height;
  if (in_image && tiles.all(x0, y0, x1, y1)) return Verdict::kInside;
  return Verdict::kMixed;
}

// ORs `bits` (n <= 64 consecutive voxels from linear index `first`) into the
// occupancy words. Blocks carved in parallel can share a word.
void or_bits(std::uint64_t* words, std::uint32_t first, std::uint64_t bits, int n) {
  if (bits == 0) return;
  const std::uint32_t w = first >> 6;
  const unsigned shift = first & 63U;
  std::atomic_ref<std::uint64_t>(words[w]).fetch_or(bits << shift, std::memory_order_relaxed);
  if (shift != 0 && static_cast<int>(shift) + n > 64) {
    std::atomic_ref<std::uint64_t>(words[w + 1])
        .fetch_or(bits >> (64U - shift), std::memory_order_relaxed);
  }
}

}  // namespace

struct CpuCarver::Impl {
  std::unique_ptr<tbb::task_arena> arena;
  std::vector<MaskTiles> tiles;
  std::vector<CamParams> params;
  std::atomic<std::int64_t> nodes{0};
  std::atomic<std::int64_t> leaf_tests{0};
  std::atomic<std::int64_t> exact_tests{0};
};

CpuCarver::CpuCarver(const CarveOptions& options)
    : options_(options), impl_(std::make_unique<Impl>()) {
  options_.check();
  if (options_.threads > 0) impl_->arena = std::make_unique<tbb::task_arena>(options_.threads);
}

CpuCarver::~CpuCarver() = default;

CpuCarver::Stats CpuCarver::last_stats() const {
  return {impl_->nodes.load(), impl_->leaf_tests.load(), impl_->exact_tests.load()};
}

namespace {

struct Counters {
  std::int64_t nodes = 0;
  std::int64_t leaf_tests = 0;
  std::int64_t exact_tests = 0;
};

class BlockCarver {
 public:
  BlockCarver(const GridSpec& g, const Rig& rig, const std::vector<cv::Mat>& masks,
              const std::vector<CamParams>& params, const std::vector<MaskTiles>& tiles,
              std::uint64_t* words)
      : g_(g),
        vs_(g.voxel_size()),
        rig_(rig),
        masks_(masks),
        params_(params),
        tiles_(tiles),
        words_(words) {}

  void node(int x0, int y0, int z0, int size, std::uint32_t active) {
    const int x1 = std::min(x0 + size, g_.nx), y1 = std::min(y0 + size, g_.ny),
              z1 = std::min(z0 + size, g_.nz);
    if (x0 >= x1 || y0 >= y1 || z0 >= z1) return;
    ++counters.nodes;
    const Eigen::Vector3d lo = g_.centre(x0, y0, z0);
    const Eigen::Vector3d hi = g_.centre(x1 - 1, y1 - 1, z1 - 1);
    for (std::uint32_t a = active; a != 0; a &= a - 1) {
      const int c = std::countr_zero(a);
      const Verdict verdict = classify(params_[static_cast<std::size_t>(c)],
                                       tiles_[static_cast<std::size_t>(c)], lo, hi);
      if (verdict == Verdict::kOutside) return;
      if (verdict == Verdict::kInside) active &= ~(1U << c);
    }
    if (active == 0) {
      fill(x0, y0, z0, x1, y1, z1);
      return;
    }
    if (size <= kLeaf) {
      leaf(x0, y0, z0, x1, y1, z1, active);
      return;
    }
    const int h = size / 2;
    for (int k = 0; k < 2; ++k) {
      for (int j = 0; j < 2; ++j) {
        for (int i = 0; i < 2; ++i) node(x0 + i * h, y0 + j * h, z0 + k * h, h, active);
      }
    }
  }

  Counters counters;

 private:
  void fill(int x0, int y0, int z0, int x1, int y1, int z1) {
    for (int z = z0; z < z1; ++z) {
      for (int y = y0; y < y1; ++y) {
        // Rows wider than 64 voxels are split into 64-voxel runs.
        for (int x = x0; x < x1; x += 64) {
          const int m = std::min(64, x1 - x);
          const std::uint64_t bits = m == 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << m) - 1;
          or_bits(words_, g_.index(x, y, z), bits, m);
        }
      }
    }
  }

  void leaf(int x0, int y0, int z0, int x1, int y1, int z1, std::uint32_t active) {
    const int n = x1 - x0;
    const std::uint64_t all = (std::uint64_t{1} << n) - 1;
    for (int z = z0; z < z1; ++z) {
      for (int y = y0; y < y1; ++y) {
        std::uint64_t alive = all;
        for (std::uint32_t a = active; a != 0 && alive != 0; a &= a - 1) {
          const int c = std::countr_zero(a);
          alive = test_row(c, x0, y, z, n, alive);
        }
        or_bits(words_, g_.index(x0, y, z), alive, n);
      }
    }
  }

  // Tests voxels x0 .. x0+n-1 of row (y, z) still in `alive` against camera c.
  std::uint64_t test_row(int c, int x0, int y, int z, int n, std::uint64_t alive) {
    const CamParams& p = params_[static_cast<std::size_t>(c)];
    const cv::Mat& mask = masks_[static_cast<std::size_t>(c)];
    const Eigen::Vector3d b = g_.centre(x0, y, z);
    const double bx = p.r[0] * b.x() + p.r[1] * b.y() + p.r[2] * b.z() + p.t[0];
    const double by = p.r[3] * b.x() + p.r[4] * b.y() + p.r[5] * b.z() + p.t[1];
    const double bz = p.r[6] * b.x() + p.r[7] * b.y() + p.r[8] * b.z() + p.t[2];
    const double dx = p.r[0] * vs_.x(), dy = p.r[3] * vs_.x(), dz = p.r[6] * vs_.x();
    for (int i = 0; i < n; ++i) {
      if (((alive >> i) & 1U) == 0) continue;
      ++counters.leaf_tests;
      const double cx = bx + i * dx, cy = by + i * dy, cz = bz + i * dz;
      bool keep = false;
      bool exact = cz <= kMinDepth;
      if (!exact) {
        const double inv = 1.0 / cz;
        double xn = cx * inv, yn = cy * inv;
        if (p.distorted) {
          const double r2 = xn * xn + yn * yn;
          if (r2 > kMaxFastR2) {
            exact = true;
          } else {
            const double radial = 1.0 + r2 * (p.k1 + r2 * (p.k2 + r2 * p.k3));
            const double xd = xn * radial + 2.0 * p.p1 * xn * yn + p.p2 * (r2 + 2.0 * xn * xn);
            const double yd = yn * radial + p.p1 * (r2 + 2.0 * yn * yn) + 2.0 * p.p2 * xn * yn;
            xn = xd;
            yn = yd;
          }
        }
        if (!exact) {
          const double fu = p.fx * xn + p.skew * yn + p.cx + 0.5;
          const double fv = p.fy * yn + p.cy + 0.5;
          if (fu < -1.0 || fv < -1.0 || fu > p.width + 1.0 || fv > p.height + 1.0) {
            keep = false;  // far outside the image: no rounding doubt
          } else {
            const double iu = std::floor(fu), iv = std::floor(fv);
            const double ru = fu - iu, rv = fv - iv;
            if (ru < kRoundingEps || ru > 1.0 - kRoundingEps || rv < kRoundingEps ||
                rv > 1.0 - kRoundingEps) {
              exact = true;
            } else if (iu >= 0.0 && iv >= 0.0 && iu < p.width && iv < p.height) {
              keep = mask.at<std::uint8_t>(static_cast<int>(iv), static_cast<int>(iu)) != 0;
            }
          }
        }
      }
      if (exact) {
        ++counters.exact_tests;
        keep = centre_in_mask(rig_.cameras[static_cast<std::size_t>(c)], mask,
                              g_.centre(x0 + i, y, z));
      }
      if (!keep) alive &= ~(std::uint64_t{1} << i);
    }
    return alive;
  }

  const GridSpec& g_;
  Eigen::Vector3d vs_;
  const Rig& rig_;
  const std::vector<cv::Mat>& masks_;
  const std::vector<CamParams>& params_;
  const std::vector<MaskTiles>& tiles_;
  std::uint64_t* words_;
};

}  // namespace

void CpuCarver::carve(const Rig& rig, const std::vector<cv::Mat>& masks, Occupancy& out) {
  check_carve_inputs(rig, masks);
  if (rig.size() > 32) {
    throw Error(fmt::format("cpu carver: at most 32 cameras supported, rig has {}", rig.size()));
  }
  const GridSpec& g = options_.grid;
  out.reset(g);
  Impl& m = *impl_;
  const auto ncam = static_cast<std::size_t>(rig.size());
  m.tiles.resize(ncam);
  m.params.resize(ncam);
  m.nodes = 0;
  m.leaf_tests = 0;
  m.exact_tests = 0;

  const int largest = std::max({g.nx, g.ny, g.nz});
  int root = kLeaf;
  while (root < largest) root *= 2;
  // Parallel work items: a 4x4x4 split of the root (fewer if the grid is small).
  const int block = std::max(kLeaf, root / 4);
  const int bx = (g.nx + block - 1) / block, by = (g.ny + block - 1) / block,
            bz = (g.nz + block - 1) / block;
  const std::uint32_t all_cameras = ncam == 32 ? ~std::uint32_t{0} : (std::uint32_t{1} << ncam) - 1;

  auto run = [&] {
    tbb::parallel_for(std::size_t{0}, ncam, [&](std::size_t i) {
      m.params[i] = make_params(rig.cameras[i]);
      m.tiles[i].build(masks[i]);
    });
    tbb::parallel_for(0, bx * by * bz, [&](int b) {
      BlockCarver carver(g, rig, masks, m.params, m.tiles, out.words().data());
      const int ix = b % bx, iy = (b / bx) % by, iz = b / (bx * by);
      carver.node(ix * block, iy * block, iz * block, block, all_cameras);
      m.nodes += carver.counters.nodes;
      m.leaf_tests += carver.counters.leaf_tests;
      m.exact_tests += carver.counters.exact_tests;
    });
  };
  if (m.arena) {
    m.arena->execute(run);
  } else {
    run();
  }
}

}  // namespace hullcap
