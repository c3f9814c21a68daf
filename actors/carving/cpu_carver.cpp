#include "actors/carving/cpu_carver.hpp"

#include "actors/carving/gold_carver.hpp"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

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
  // Camera coordinates of voxel centres as an affine map of voxel indices:
  // centre(x, y, z) in camera space = origin + x * step_x + y * step_y + z * step_z.
  std::array<double, 3> origin, step_x, step_y, step_z;  // metres
};

CamParams make_params(const Camera& cam, const GridSpec& grid) {
  CamParams p{};
  const Eigen::Vector3d o = cam.R * grid.centre(0, 0, 0) + cam.t;
  const Eigen::Vector3d vs = grid.voxel_size();
  const Eigen::Vector3d sx = cam.R.col(0) * vs.x(), sy = cam.R.col(1) * vs.y(),
                        sz = cam.R.col(2) * vs.z();
  for (int i = 0; i < 3; ++i) {
    const auto k = static_cast<std::size_t>(i);
    p.origin[k] = o(i);
    p.step_x[k] = sx(i);
    p.step_y[k] = sy(i);
    p.step_z[k] = sz(i);
  }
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
Verdict classify(const CamParams& p, const MaskTiles& tiles, int vx0, int vy0, int vz0, int vx1,
                 int vy1, int vz1) {
  // Camera-space corners of the box of voxel centres [vx0, vx1] x [vy0, vy1] x [vz0, vz1].
  std::array<double, 3> base, ex, ey, ez;
  for (std::size_t i = 0; i < 3; ++i) {
    base[i] = p.origin[i] + vx0 * p.step_x[i] + vy0 * p.step_y[i] + vz0 * p.step_z[i];
    ex[i] = (vx1 - vx0) * p.step_x[i];
    ey[i] = (vy1 - vy0) * p.step_y[i];
    ez[i] = (vz1 - vz0) * p.step_z[i];
  }
  double xmin = std::numeric_limits<double>::infinity(), xmax = -xmin;
  double ymin = xmin, ymax = -xmin;
  for (int c = 0; c < 8; ++c) {
    const double fx = (c & 1) != 0 ? 1.0 : 0.0, fy = (c & 2) != 0 ? 1.0 : 0.0,
                 fz = (c & 4) != 0 ? 1.0 : 0.0;
    const double cz = base[2] + fx * ex[2] + fy * ey[2] + fz * ez[2];
    // Depth is linear over the box: all corners in front => the whole box is.
    if (cz <= kMinDepth) return Verdict::kMixed;
    const double cx = base[0] + fx * ex[0] + fy * ey[0] + fz * ez[0];
    const double cy = base[1] + fx * ex[1] + fy * ey[1] + fz * ez[1];
    const double inv = 1.0 / cz;
    const double xn = cx * inv, yn = cy * inv;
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

// Camera-space centre of a row's first voxel and the step to the next one.
struct RowInput {
  double bx, by, bz;  // metres
  double dx, dy, dz;  // metres per voxel along x
};

// Fast-path verdicts for the kLeaf voxels of a row in one camera: bit i of
// keep = centre i lands on a non-zero mask pixel; bit i of doubt = the fast
// arithmetic cannot be trusted for it (see kRoundingEps) and gold decides.
struct RowVerdict {
  std::uint32_t keep;
  std::uint32_t doubt;
};

using RowFn = RowVerdict (*)(const CamParams&, const std::uint8_t*, std::size_t, const RowInput&);

// The projection is written as straight-line loops over the row so the
// compiler vectorises it; the mask look-ups are branch-free.
template <bool kDistorted>
[[gnu::always_inline]] inline RowVerdict row_kernel(const CamParams& p, const std::uint8_t* mask,
                                                    std::size_t step, const RowInput& in) {
  double fu[kLeaf], fv[kLeaf];
  bool bad[kLeaf];
  for (int i = 0; i < kLeaf; ++i) {
    const double cx = in.bx + i * in.dx, cy = in.by + i * in.dy, cz = in.bz + i * in.dz;
    const bool front = cz > kMinDepth;
    const double inv = 1.0 / (front ? cz : 1.0);
    double xn = cx * inv, yn = cy * inv;
    bool far_off_axis = false;
    if constexpr (kDistorted) {
      const double r2 = xn * xn + yn * yn;
      far_off_axis = r2 > kMaxFastR2;
      const double radial = 1.0 + r2 * (p.k1 + r2 * (p.k2 + r2 * p.k3));
      const double xd = xn * radial + 2.0 * p.p1 * xn * yn + p.p2 * (r2 + 2.0 * xn * xn);
      const double yd = yn * radial + p.p1 * (r2 + 2.0 * yn * yn) + 2.0 * p.p2 * xn * yn;
      xn = xd;
      yn = yd;
    }
    fu[i] = p.fx * xn + p.skew * yn + p.cx + 0.5;
    fv[i] = p.fy * yn + p.cy + 0.5;
    bad[i] = !front || far_off_axis;
  }
  const double w = p.width, h = p.height;
  std::uint32_t keep = 0, doubt = 0;
  for (int i = 0; i < kLeaf; ++i) {
    const double u = fu[i], v = fv[i];
    // Far outside the image (or NaN): carved, no rounding doubt.
    const bool near_image = u >= -1.0 && v >= -1.0 && u <= w + 1.0 && v <= h + 1.0;
    // floor(x) + 1 by truncation of a non-negative number.
    const double us = near_image ? u + 1.0 : 0.5, vs = near_image ? v + 1.0 : 0.5;
    const int iu1 = static_cast<int>(us), iv1 = static_cast<int>(vs);
    const double ru = us - iu1, rv = vs - iv1;
    const bool rounding = ru < kRoundingEps || ru > 1.0 - kRoundingEps || rv < kRoundingEps ||
                          rv > 1.0 - kRoundingEps;
    const int iu = iu1 - 1, iv = iv1 - 1;
    const bool inside = near_image && iu >= 0 && iv >= 0 && iu < p.width && iv < p.height;
    const std::size_t at =
        inside ? static_cast<std::size_t>(iv) * step + static_cast<std::size_t>(iu) : 0;
    const bool on = inside && mask[at] != 0;
    keep |= static_cast<std::uint32_t>(on && !bad[i]) << i;
    doubt |= static_cast<std::uint32_t>(bad[i] || (near_image && rounding)) << i;
  }
  return {keep, doubt};
}

RowVerdict row_portable(const CamParams& p, const std::uint8_t* mask, std::size_t step,
                        const RowInput& in) {
  return p.distorted ? row_kernel<true>(p, mask, step, in) : row_kernel<false>(p, mask, step, in);
}

#if defined(__x86_64__) && defined(__GNUC__)
// The same computation, four voxels per AVX2 register (kLeaf == 4).
template <bool kDistorted>
[[gnu::target("avx2"), gnu::always_inline]] inline RowVerdict row_avx2_impl(
    const CamParams& p, const std::uint8_t* mask, std::size_t step, const RowInput& in) {
  static_assert(kLeaf == 4, "one AVX2 register of doubles per row");
  const __m256d lane = _mm256_set_pd(3.0, 2.0, 1.0, 0.0);
  const __m256d cx =
      _mm256_add_pd(_mm256_set1_pd(in.bx), _mm256_mul_pd(lane, _mm256_set1_pd(in.dx)));
  const __m256d cy =
      _mm256_add_pd(_mm256_set1_pd(in.by), _mm256_mul_pd(lane, _mm256_set1_pd(in.dy)));
  const __m256d cz =
      _mm256_add_pd(_mm256_set1_pd(in.bz), _mm256_mul_pd(lane, _mm256_set1_pd(in.dz)));
  const __m256d one = _mm256_set1_pd(1.0);
  const __m256d front = _mm256_cmp_pd(cz, _mm256_set1_pd(kMinDepth), _CMP_GT_OQ);
  const __m256d inv = _mm256_div_pd(one, _mm256_blendv_pd(one, cz, front));
  __m256d xn = _mm256_mul_pd(cx, inv), yn = _mm256_mul_pd(cy, inv);
  __m256d bad = _mm256_xor_pd(front, _mm256_castsi256_pd(_mm256_set1_epi64x(-1)));
  if constexpr (kDistorted) {
    const __m256d x2 = _mm256_mul_pd(xn, xn), y2 = _mm256_mul_pd(yn, yn),
                  xy = _mm256_mul_pd(xn, yn);
    const __m256d r2 = _mm256_add_pd(x2, y2);
    bad = _mm256_or_pd(bad, _mm256_cmp_pd(r2, _mm256_set1_pd(kMaxFastR2), _CMP_GT_OQ));
    __m256d radial = _mm256_add_pd(_mm256_set1_pd(p.k2), _mm256_mul_pd(r2, _mm256_set1_pd(p.k3)));
    radial = _mm256_add_pd(_mm256_set1_pd(p.k1), _mm256_mul_pd(r2, radial));
    radial = _mm256_add_pd(one, _mm256_mul_pd(r2, radial));
    const __m256d two = _mm256_set1_pd(2.0);
    const __m256d xd = _mm256_add_pd(
        _mm256_add_pd(_mm256_mul_pd(xn, radial), _mm256_mul_pd(_mm256_set1_pd(2.0 * p.p1), xy)),
        _mm256_mul_pd(_mm256_set1_pd(p.p2), _mm256_add_pd(r2, _mm256_mul_pd(two, x2))));
    const __m256d yd = _mm256_add_pd(
        _mm256_add_pd(
            _mm256_mul_pd(yn, radial),
            _mm256_mul_pd(_mm256_set1_pd(p.p1), _mm256_add_pd(r2, _mm256_mul_pd(two, y2)))),
        _mm256_mul_pd(_mm256_set1_pd(2.0 * p.p2), xy));
    xn = xd;
    yn = yd;
  }
  const __m256d fu = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(_mm256_set1_pd(p.fx), xn),
                                                 _mm256_mul_pd(_mm256_set1_pd(p.skew), yn)),
                                   _mm256_set1_pd(p.cx + 0.5));
  const __m256d fv =
      _mm256_add_pd(_mm256_mul_pd(_mm256_set1_pd(p.fy), yn), _mm256_set1_pd(p.cy + 0.5));
  const __m256d m1 = _mm256_set1_pd(-1.0);
  const __m256d near_image = _mm256_and_pd(
      _mm256_and_pd(_mm256_cmp_pd(fu, m1, _CMP_GE_OQ), _mm256_cmp_pd(fv, m1, _CMP_GE_OQ)),
      _mm256_and_pd(_mm256_cmp_pd(fu, _mm256_set1_pd(p.width + 1.0), _CMP_LE_OQ),
                    _mm256_cmp_pd(fv, _mm256_set1_pd(p.height + 1.0), _CMP_LE_OQ)));
  const __m256d half = _mm256_set1_pd(0.5);
  const __m256d us = _mm256_blendv_pd(half, _mm256_add_pd(fu, one), near_image);
  const __m256d vs = _mm256_blendv_pd(half, _mm256_add_pd(fv, one), near_image);
  const __m128i iu1 = _mm256_cvttpd_epi32(us), iv1 = _mm256_cvttpd_epi32(vs);
  const __m256d ru = _mm256_sub_pd(us, _mm256_cvtepi32_pd(iu1));
  const __m256d rv = _mm256_sub_pd(vs, _mm256_cvtepi32_pd(iv1));
  const __m256d eps = _mm256_set1_pd(kRoundingEps), eps1 = _mm256_set1_pd(1.0 - kRoundingEps);
  const __m256d rounding = _mm256_or_pd(
      _mm256_or_pd(_mm256_cmp_pd(ru, eps, _CMP_LT_OQ), _mm256_cmp_pd(ru, eps1, _CMP_GT_OQ)),
      _mm256_or_pd(_mm256_cmp_pd(rv, eps, _CMP_LT_OQ), _mm256_cmp_pd(rv, eps1, _CMP_GT_OQ)));
  const auto doubt = static_cast<std::uint32_t>(
      _mm256_movemask_pd(_mm256_or_pd(bad, _mm256_and_pd(near_image, rounding))));
  const auto good = static_cast<std::uint32_t>(_mm256_movemask_pd(near_image)) & ~doubt;
  // Pixel (iu, iv) = (iu1 - 1, iv1 - 1); inside iff 1 <= iu1 <= width, 1 <= iv1 <= height.
  const __m128i zero = _mm_setzero_si128();
  const __m128i in_u =
      _mm_and_si128(_mm_cmpgt_epi32(iu1, zero), _mm_cmplt_epi32(iu1, _mm_set1_epi32(p.width + 1)));
  const __m128i in_v =
      _mm_and_si128(_mm_cmpgt_epi32(iv1, zero), _mm_cmplt_epi32(iv1, _mm_set1_epi32(p.height + 1)));
  const auto inside =
      static_cast<std::uint32_t>(_mm_movemask_ps(_mm_castsi128_ps(_mm_and_si128(in_u, in_v)))) &
      good;
  alignas(16) std::int32_t u[4], v[4];
  _mm_store_si128(reinterpret_cast<__m128i*>(u), iu1);
  _mm_store_si128(reinterpret_cast<__m128i*>(v), iv1);
  std::uint32_t keep = 0;
  for (std::uint32_t b = inside; b != 0; b &= b - 1) {
    const int i = std::countr_zero(b);
    const std::size_t at =
        static_cast<std::size_t>(v[i] - 1) * step + static_cast<std::size_t>(u[i] - 1);
    keep |= static_cast<std::uint32_t>(mask[at] != 0) << i;
  }
  return {keep, doubt};
}

[[gnu::target("avx2")]] RowVerdict row_avx2(const CamParams& p, const std::uint8_t* mask,
                                            std::size_t step, const RowInput& in) {
  return p.distorted ? row_avx2_impl<true>(p, mask, step, in)
                     : row_avx2_impl<false>(p, mask, step, in);
}
#endif

// AVX2 where the CPU has it (chosen once, at run time), else portable code.
RowFn select_row_fn() {
#if defined(__x86_64__) && defined(__GNUC__)
  if (__builtin_cpu_supports("avx2")) return &row_avx2;
#endif
  return &row_portable;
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
      : g_(g), rig_(rig), masks_(masks), params_(params), tiles_(tiles), words_(words) {}

  void node(int x0, int y0, int z0, int size, std::uint32_t active) {
    const int x1 = std::min(x0 + size, g_.nx), y1 = std::min(y0 + size, g_.ny),
              z1 = std::min(z0 + size, g_.nz);
    if (x0 >= x1 || y0 >= y1 || z0 >= z1) return;
    ++counters.nodes;
    // The camera that carved the last node is tried first: neighbouring
    // nodes tend to fall outside the same silhouette.
    std::uint32_t order = active;
    if (((active >> hint_) & 1U) != 0) {
      const Verdict verdict =
          classify(params_[static_cast<std::size_t>(hint_)],
                   tiles_[static_cast<std::size_t>(hint_)], x0, y0, z0, x1 - 1, y1 - 1, z1 - 1);
      if (verdict == Verdict::kOutside) return;
      if (verdict == Verdict::kInside) active &= ~(1U << hint_);
      order &= ~(1U << hint_);
    }
    for (std::uint32_t a = order; a != 0; a &= a - 1) {
      const int c = std::countr_zero(a);
      const Verdict verdict =
          classify(params_[static_cast<std::size_t>(c)], tiles_[static_cast<std::size_t>(c)], x0,
                   y0, z0, x1 - 1, y1 - 1, z1 - 1);
      if (verdict == Verdict::kOutside) {
        hint_ = c;
        return;
      }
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
    const std::uint32_t all = (std::uint32_t{1} << n) - 1;
    for (int z = z0; z < z1; ++z) {
      for (int y = y0; y < y1; ++y) {
        std::uint32_t alive = all;
        for (std::uint32_t a = active; a != 0 && alive != 0; a &= a - 1) {
          alive = test_row(std::countr_zero(a), x0, y, z, alive);
        }
        or_bits(words_, g_.index(x0, y, z), alive, n);
      }
    }
  }

  // Tests the voxels of row (y, z) from x0 that are still in `alive` against
  // camera c; returns those kept.
  std::uint32_t test_row(int c, int x0, int y, int z, std::uint32_t alive) {
    const CamParams& p = params_[static_cast<std::size_t>(c)];
    const cv::Mat& mask = masks_[static_cast<std::size_t>(c)];
    RowInput in;
    in.bx = p.origin[0] + x0 * p.step_x[0] + y * p.step_y[0] + z * p.step_z[0];
    in.by = p.origin[1] + x0 * p.step_x[1] + y * p.step_y[1] + z * p.step_z[1];
    in.bz = p.origin[2] + x0 * p.step_x[2] + y * p.step_y[2] + z * p.step_z[2];
    in.dx = p.step_x[0];
    in.dy = p.step_x[1];
    in.dz = p.step_x[2];
    const RowVerdict v = row_fn_(p, mask.data, mask.step[0], in);
    counters.leaf_tests += kLeaf;  // a row is computed whole
    std::uint32_t keep = v.keep & alive;
    // Gold's arithmetic for the doubtful ones (near a rounding boundary or
    // the camera plane): bit-identity with GoldCarver rests on this.
    for (std::uint32_t d = v.doubt & alive; d != 0; d &= d - 1) {
      const int i = std::countr_zero(d);
      ++counters.exact_tests;
      const bool k =
          centre_in_mask(rig_.cameras[static_cast<std::size_t>(c)], mask, g_.centre(x0 + i, y, z));
      keep = k ? keep | (1U << i) : keep & ~(1U << i);
    }
    return keep;
  }

  const GridSpec& g_;
  const Rig& rig_;
  const std::vector<cv::Mat>& masks_;
  const std::vector<CamParams>& params_;
  const std::vector<MaskTiles>& tiles_;
  std::uint64_t* words_;
  RowFn row_fn_ = select_row_fn();
  int hint_ = 0;  // camera that carved the last node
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
      m.params[i] = make_params(rig.cameras[i], g);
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
