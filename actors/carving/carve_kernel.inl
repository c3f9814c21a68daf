// The fast carver's kernel body (see carve_kernel.hpp). Included once per
// instruction set by cpu_carver_portable.cpp and cpu_carver_avx2.cpp, each
// defining HULLCAP_CARVE_ISA (the namespace) and HULLCAP_CARVE_AVX2 (0 or 1).
// Everything here has internal linkage or lives in that namespace, so the two
// builds never share a compiled function.
//
// Octree: a node is the box of voxel centres [x0, x1) x [y0, y1) x [z0, z1).
// Per active camera its centres are bounded in the image (interval arithmetic
// through the lens distortion) and tested against the tile summary: wholly
// outside -> carved; wholly inside -> the camera is dropped for the subtree;
// otherwise recurse. Leaves (4^3) project every centre with the fast affine
// arithmetic; a projection within kRoundingEps px of a pixel-rounding
// boundary (or behind / far off the camera axis) is decided by gold's
// arithmetic, so the result is bit-identical to GoldCarver.
#if !defined(HULLCAP_CARVE_ISA) || !defined(HULLCAP_CARVE_AVX2)
#error "define HULLCAP_CARVE_ISA and HULLCAP_CARVE_AVX2 before including carve_kernel.inl"
#endif

#include "actors/carving/carve_kernel.hpp"

#include <atomic>
#include <bit>
#include <cstddef>
#include <cstdint>

#if HULLCAP_CARVE_AVX2
#include <immintrin.h>
#endif

namespace hullcap::carve_kernel::HULLCAP_CARVE_ISA {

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
// The float32 leaf path runs where its error bound (pixels) is below this.
constexpr double kMaxFloatBound = 1e-2;

// std::min / std::max are templates: instantiated here they could be merged
// with the other build's copy at link time. These have internal linkage.
inline double dmin(double a, double b) { return b < a ? b : a; }
inline double dmax(double a, double b) { return a < b ? b : a; }
inline int imin(int a, int b) { return b < a ? b : a; }
inline double dabs(double a) { return a < 0 ? -a : a; }

struct Interval {
  double lo;
  double hi;
};

Interval operator+(Interval a, Interval b) { return {a.lo + b.lo, a.hi + b.hi}; }
Interval operator*(Interval a, Interval b) {
  const double p0 = a.lo * b.lo, p1 = a.lo * b.hi, p2 = a.hi * b.lo, p3 = a.hi * b.hi;
  return {dmin(dmin(p0, p1), dmin(p2, p3)), dmax(dmax(p0, p1), dmax(p2, p3))};
}
Interval scale(double k, Interval a) {
  return k >= 0 ? Interval{k * a.lo, k * a.hi} : Interval{k * a.hi, k * a.lo};
}
Interval square(Interval a) {
  const double l = a.lo * a.lo, h = a.hi * a.hi;
  if (a.lo <= 0 && a.hi >= 0) return {0.0, dmax(l, h)};
  return {dmin(l, h), dmax(l, h)};
}

// True if a bit of [a, b] (inclusive) of the bit row is set.
inline bool any_bit(const std::uint64_t* row, int a, int b) {
  const int wa = a >> 6, wb = b >> 6;
  const std::uint64_t lo = ~std::uint64_t{0} << (a & 63);
  const std::uint64_t hi = ~std::uint64_t{0} >> (63 - (b & 63));
  if (wa == wb) return (row[wa] & lo & hi) != 0;
  if ((row[wa] & lo) != 0) return true;
  for (int w = wa + 1; w < wb; ++w) {
    if (row[w] != 0) return true;
  }
  return (row[wb] & hi) != 0;
}

// True if every bit of [a, b] (inclusive) of the bit row is set.
inline bool all_bits(const std::uint64_t* row, int a, int b) {
  const int wa = a >> 6, wb = b >> 6;
  const std::uint64_t lo = ~std::uint64_t{0} << (a & 63);
  const std::uint64_t hi = ~std::uint64_t{0} >> (63 - (b & 63));
  if (wa == wb) return (~row[wa] & lo & hi) == 0;
  if ((~row[wa] & lo) != 0) return false;
  for (int w = wa + 1; w < wb; ++w) {
    if (row[w] != ~std::uint64_t{0}) return false;
  }
  return (~row[wb] & hi) == 0;
}

inline bool none_in(const MaskTileView& t, int x0, int y0, int x1, int y1) {
  const int tx0 = x0 >> MaskTiles::kTileShift, tx1 = x1 >> MaskTiles::kTileShift;
  const int ty0 = y0 >> MaskTiles::kTileShift, ty1 = y1 >> MaskTiles::kTileShift;
  const auto stride = static_cast<std::size_t>(t.tile_words);
  for (int ty = ty0; ty <= ty1; ++ty) {
    if (any_bit(t.any + static_cast<std::size_t>(ty) * stride, tx0, tx1)) return false;
  }
  return true;
}

inline bool all_in(const MaskTileView& t, int x0, int y0, int x1, int y1) {
  const int tx0 = x0 >> MaskTiles::kTileShift, tx1 = x1 >> MaskTiles::kTileShift;
  const int ty0 = y0 >> MaskTiles::kTileShift, ty1 = y1 >> MaskTiles::kTileShift;
  const auto stride = static_cast<std::size_t>(t.tile_words);
  for (int ty = ty0; ty <= ty1; ++ty) {
    if (!all_bits(t.full + static_cast<std::size_t>(ty) * stride, tx0, tx1)) return false;
  }
  return true;
}

// Pixel-exact test of a rectangle at most 32 pixels wide: per row, its bits
// out of two neighbouring pixel columns (one spare column after the last,
// and rows padded, so the reads never leave the buffer). Columns are stored
// row after row, so the AVX2 build takes 8 rows per instruction. Sets none
// (every pixel zero) and all (every pixel non-zero).
#if HULLCAP_CARVE_AVX2
inline void pixel_rect(const MaskTileView& t, int x0, int y0, int x1, int y1, bool& none,
                       bool& all) {
  const int n = x1 - x0 + 1, rows = y1 - y0 + 1;
  const std::uint32_t* a =
      t.pixels + static_cast<std::size_t>(x0 >> 5) * static_cast<std::size_t>(t.pixel_stride);
  const std::uint32_t* b = a + t.pixel_stride;
  const __m128i right = _mm_cvtsi32_si128(x0 & 31), left = _mm_cvtsi32_si128(32 - (x0 & 31));
  const __m256i want =
      _mm256_set1_epi32(static_cast<int>(n == 32 ? ~0U : (std::uint32_t{1} << n) - 1));
  const auto bits = [&](int y) {
    const __m256i wa = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(a + y));
    const __m256i wb = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(b + y));
    // A shift by 32 (x0 on a column boundary) gives 0.
    return _mm256_and_si256(
        _mm256_or_si256(_mm256_srl_epi32(wa, right), _mm256_sll_epi32(wb, left)), want);
  };
  __m256i any = _mm256_setzero_si256(), miss = _mm256_setzero_si256();
  if (rows >= 8) {
    // Whole groups of 8 rows; the last group overlaps the one before (OR and
    // AND do not mind a row seen twice).
    for (int y = y0;; y += 8) {
      const int yy = y + 8 > y1 + 1 ? y1 - 7 : y;
      const __m256i v = bits(yy);
      any = _mm256_or_si256(any, v);
      miss = _mm256_or_si256(miss, _mm256_xor_si256(v, want));
      if (yy + 8 > y1) break;
    }
  } else {
    const __m256i lane = _mm256_set_epi32(7, 6, 5, 4, 3, 2, 1, 0);
    const __m256i used = _mm256_cmpgt_epi32(_mm256_set1_epi32(rows), lane);
    const __m256i v = _mm256_and_si256(bits(y0), used);
    any = v;
    miss = _mm256_and_si256(_mm256_xor_si256(v, want), used);
  }
  none = _mm256_testz_si256(any, any) != 0;
  all = _mm256_testz_si256(miss, miss) != 0;
}
#else
inline void pixel_rect(const MaskTileView& t, int x0, int y0, int x1, int y1, bool& none,
                       bool& all) {
  const int n = x1 - x0 + 1;
  const std::uint64_t want = (std::uint64_t{1} << n) - 1;
  const std::uint32_t* a =
      t.pixels + static_cast<std::size_t>(x0 >> 5) * static_cast<std::size_t>(t.pixel_stride);
  const std::uint32_t* b = a + t.pixel_stride;
  std::uint64_t any = 0, miss = 0;
  for (int y = y0; y <= y1; ++y) {
    const std::uint64_t w = std::uint64_t{a[y]} | (std::uint64_t{b[y]} << 32);
    const std::uint64_t v = (w >> (x0 & 31)) & want;
    any |= v;
    miss |= v ^ want;
  }
  none = any == 0;
  all = miss == 0;
}
#endif

// Rectangles this small (pixels) are tested pixel by pixel, larger ones
// tile by tile.
constexpr int kPixelExactWidth = MaskTiles::kExactWidth;
constexpr int kPixelExactHeight = MaskTiles::kExactHeight;

enum class Verdict { kOutside, kInside, kMixed };

// Pads a bound of u + 0.5 (or v + 0.5) for the rounding differences
// between it and gold's arithmetic.
inline void pad(Interval& i) {
  const double e = 1e-6 + 1e-9 * dmax(i.lo < 0 ? -i.lo : i.lo, i.hi < 0 ? -i.hi : i.hi);
  i.lo = i.lo - e;
  i.hi = i.hi + e;
}

[[gnu::always_inline]] inline Verdict footprint(const CamParams& p, const MaskTileView& tiles,
                                                Interval u, Interval v);
[[gnu::always_inline]] inline Verdict footprint_pixels(const MaskTileView& tiles, int x0, int y0,
                                                       int x1, int y1, bool in_image);

#if HULLCAP_CARVE_AVX2
inline double hmin4(__m256d a, __m256d b) {
  const __m256d m = _mm256_min_pd(a, b);
  const __m128d h = _mm_min_pd(_mm256_castpd256_pd128(m), _mm256_extractf128_pd(m, 1));
  return _mm_cvtsd_f64(_mm_min_sd(h, _mm_unpackhi_pd(h, h)));
}
inline double hmax4(__m256d a, __m256d b) {
  const __m256d m = _mm256_max_pd(a, b);
  const __m128d h = _mm_max_pd(_mm256_castpd256_pd128(m), _mm256_extractf128_pd(m, 1));
  return _mm_cvtsd_f64(_mm_max_sd(h, _mm_unpackhi_pd(h, h)));
}

// classify() for an undistorted camera: the 8 corners in homogeneous pixel
// coordinates, u + 0.5 = U / W directly (no interval arithmetic).
[[gnu::always_inline]] inline Verdict classify_pinhole(const CamParams& p,
                                                       const MaskTileView& tiles, int vx0, int vy0,
                                                       int vz0, int vx1, int vy1, int vz1) {
  const __m256d fx = _mm256_set_pd(1.0, 0.0, 1.0, 0.0), fy = _mm256_set_pd(1.0, 1.0, 0.0, 0.0);
  const double dx = vx1 - vx0, dy = vy1 - vy0, dz = vz1 - vz0;
  const auto corners = [&](std::size_t i, __m256d& lo, __m256d& hi) {
    const double base = p.hom_origin[i] + vx0 * p.hom_x[i] + vy0 * p.hom_y[i] + vz0 * p.hom_z[i];
    lo = _mm256_add_pd(_mm256_set1_pd(base),
                       _mm256_add_pd(_mm256_mul_pd(fx, _mm256_set1_pd(dx * p.hom_x[i])),
                                     _mm256_mul_pd(fy, _mm256_set1_pd(dy * p.hom_y[i]))));
    hi = _mm256_add_pd(lo, _mm256_set1_pd(dz * p.hom_z[i]));
  };
  __m256d u0, u1, v0, v1, w0, w1;
  corners(2, w0, w1);
  const __m256d min_depth = _mm256_set1_pd(kMinDepth);
  // Depth is linear over the box: all corners in front => the whole box is.
  if (_mm256_movemask_pd(_mm256_and_pd(_mm256_cmp_pd(w0, min_depth, _CMP_GT_OQ),
                                       _mm256_cmp_pd(w1, min_depth, _CMP_GT_OQ))) != 0xF) {
    return Verdict::kMixed;
  }
  corners(0, u0, u1);
  corners(1, v0, v1);
  const __m256d one = _mm256_set1_pd(1.0);
  const __m256d inv0 = _mm256_div_pd(one, w0), inv1 = _mm256_div_pd(one, w1);
  const __m256d pu0 = _mm256_mul_pd(u0, inv0), pu1 = _mm256_mul_pd(u1, inv1);
  const __m256d pv0 = _mm256_mul_pd(v0, inv0), pv1 = _mm256_mul_pd(v1, inv1);
  // A box in front of the camera projects to the convex hull of its corners.
  Interval u{hmin4(pu0, pu1), hmax4(pu0, pu1)};
  Interval v{hmin4(pv0, pv1), hmax4(pv0, pv1)};
  pad(u);
  pad(v);
  return footprint(p, tiles, u, v);
}

// An undistorted camera's per-frame constants for classify_cube (and the
// float leaf path's first centres).
struct CubeConsts {
  // Per component (U, V, W): the offsets of a cube's 4 lower corners from its
  // first, per voxel of side, [0, hx, hy, hx + hy], and hz for the upper 4.
  __m256d hxy[3], hz[3];
  // [U, V, W, 0] of the first centre and of one voxel's step along x, y, z:
  // a voxel's (U, V, W) in one register (three FMAs per node and camera).
  __m256d org, sx, sy, sz;
  // Per component, [0, 1, 2, 3] hz and the same + 2 hy: the float leaf
  // path's row pairs' first centres from the leaf's.
  __m256d kz[3], kz2[3];
  __m256d lim;      // [w - 1, h - 1, w - 1, h - 1]: the last pixel
  __m256d out_lim;  // [w - 1, h - 1, 0, 0]
  __m256d in_lim;   // [0, 0, w - 1, h - 1]
};

inline CubeConsts cube_consts(const CamParams& p) {
  CubeConsts k;
  for (std::size_t i = 0; i < 3; ++i) {
    k.hxy[i] = _mm256_set_pd(p.hom_x[i] + p.hom_y[i], p.hom_y[i], p.hom_x[i], 0.0);
    k.hz[i] = _mm256_set1_pd(p.hom_z[i]);
    k.kz[i] = _mm256_mul_pd(_mm256_set_pd(3.0, 2.0, 1.0, 0.0), k.hz[i]);
    k.kz2[i] = _mm256_add_pd(k.kz[i], _mm256_set1_pd(2.0 * p.hom_y[i]));
  }
  const auto v = [](const std::array<double, 3>& a) {
    return _mm256_set_pd(0.0, a[2], a[1], a[0]);
  };
  k.org = v(p.hom_origin);
  k.sx = v(p.hom_x);
  k.sy = v(p.hom_y);
  k.sz = v(p.hom_z);
  const double w1 = p.width - 1.0, h1 = p.height - 1.0;
  k.lim = _mm256_set_pd(h1, w1, h1, w1);
  k.out_lim = _mm256_set_pd(0.0, 0.0, h1, w1);
  k.in_lim = _mm256_set_pd(h1, w1, 0.0, 0.0);
  return k;
}

// classify_pinhole() for a whole cube of voxel centres [x0, x0 + d]^3 (in
// voxels), with the corner offsets from CubeConsts and the four min / max
// reductions, the padding and the pixel range done in one register
// [u.lo, v.lo, u.hi, v.hi].
[[gnu::always_inline]] inline __m256d hom_at(const CubeConsts& k, int x, int y, int z) {
  return _mm256_fmadd_pd(
      _mm256_set1_pd(z), k.sz,
      _mm256_fmadd_pd(_mm256_set1_pd(y), k.sy, _mm256_fmadd_pd(_mm256_set1_pd(x), k.sx, k.org)));
}

[[gnu::always_inline]] inline Verdict classify_cube(const CubeConsts& k, const MaskTileView& tiles,
                                                    int x0, int y0, int z0, int d) {
  const __m256d vd = _mm256_set1_pd(d);
  const __m256d base = hom_at(k, x0, y0, z0);
  const __m256d base_u = _mm256_permute4x64_pd(base, 0x00);
  const __m256d base_v = _mm256_permute4x64_pd(base, 0x55);
  const __m256d base_w = _mm256_permute4x64_pd(base, 0xAA);
  const auto corners = [&](std::size_t i, __m256d b, __m256d& lo, __m256d& hi) {
    lo = _mm256_fmadd_pd(vd, k.hxy[i], b);
    hi = _mm256_fmadd_pd(vd, k.hz[i], lo);
  };
  __m256d u0, u1, v0, v1, w0, w1;
  corners(2, base_w, w0, w1);
  const __m256d min_depth = _mm256_set1_pd(kMinDepth);
  // Depth is linear over the box: all corners in front => the whole box is.
  if (_mm256_movemask_pd(_mm256_and_pd(_mm256_cmp_pd(w0, min_depth, _CMP_GT_OQ),
                                       _mm256_cmp_pd(w1, min_depth, _CMP_GT_OQ))) != 0xF) {
    return Verdict::kMixed;
  }
  corners(0, base_u, u0, u1);
  corners(1, base_v, v0, v1);
  const __m256d one = _mm256_set1_pd(1.0);
  const __m256d inv0 = _mm256_div_pd(one, w0), inv1 = _mm256_div_pd(one, w1);
  const __m256d pu0 = _mm256_mul_pd(u0, inv0), pu1 = _mm256_mul_pd(u1, inv1);
  const __m256d pv0 = _mm256_mul_pd(v0, inv0), pv1 = _mm256_mul_pd(v1, inv1);
  // A box in front of the camera projects to the convex hull of its corners.
  const __m256d mnu = _mm256_min_pd(pu0, pu1), mxu = _mm256_max_pd(pu0, pu1);
  const __m256d mnv = _mm256_min_pd(pv0, pv1), mxv = _mm256_max_pd(pv0, pv1);
  // [min u01, min v01, min u23, min v23] and the same maxima (lanes 0..3).
  const __m256d mn = _mm256_min_pd(_mm256_unpacklo_pd(mnu, mnv), _mm256_unpackhi_pd(mnu, mnv));
  const __m256d mx = _mm256_max_pd(_mm256_unpacklo_pd(mxu, mxv), _mm256_unpackhi_pd(mxu, mxv));
  const __m256d lo01 = _mm256_permute2f128_pd(mn, mx, 0x20);  // [mn01, mx01]
  const __m256d hi23 = _mm256_permute2f128_pd(mn, mx, 0x31);  // [mn23, mx23]
  __m256d b = _mm256_blend_pd(_mm256_min_pd(lo01, hi23), _mm256_max_pd(lo01, hi23), 0xC);
  // pad(): 1e-6 + 1e-9 max(|lo|, |hi|) per axis, out from the bound.
  const __m256d sign_bit = _mm256_set1_pd(-0.0);
  const __m256d mag = _mm256_andnot_pd(sign_bit, b);
  const __m256d m = _mm256_max_pd(mag, _mm256_permute2f128_pd(mag, mag, 0x01));
  const __m256d e = _mm256_fmadd_pd(m, _mm256_set1_pd(1e-9), _mm256_set1_pd(1e-6));
  const __m256d out_sign = _mm256_set_pd(1.0, 1.0, -1.0, -1.0);
  b = _mm256_fmadd_pd(out_sign, e, b);
  // Pixels floor(u.lo) .. floor(u.hi) x floor(v.lo) .. floor(v.hi).
  const __m256d f = _mm256_floor_pd(b);
  // [f.lo, -f.hi] beyond [last pixel, 0] (or NaN): wholly outside the image.
  const __m256d g = _mm256_mul_pd(f, _mm256_set_pd(-1.0, -1.0, 1.0, 1.0));
  if (_mm256_movemask_pd(_mm256_cmp_pd(g, k.out_lim, _CMP_NLE_UQ)) != 0) return Verdict::kOutside;
  // [-f.lo, f.hi] within [0, last pixel]: wholly inside the image.
  const __m256d h = _mm256_xor_pd(g, sign_bit);
  const bool in_image = _mm256_movemask_pd(_mm256_cmp_pd(h, k.in_lim, _CMP_GT_OQ)) == 0;
  const __m128i r =
      _mm256_cvttpd_epi32(_mm256_min_pd(_mm256_max_pd(f, _mm256_setzero_pd()), k.lim));
  return footprint_pixels(tiles, _mm_cvtsi128_si32(r), _mm_extract_epi32(r, 1),
                          _mm_extract_epi32(r, 2), _mm_extract_epi32(r, 3), in_image);
}
#endif

// Bounds, in camera p's image, the round-half-up pixels of every voxel centre
// of [vx0, vx1] x [vy0, vy1] x [vz0, vz1] (inclusive) and classifies the box
// against the mask summary.
Verdict classify(const CamParams& p, const MaskTileView& tiles, int vx0, int vy0, int vz0, int vx1,
                 int vy1, int vz1) {
#if HULLCAP_CARVE_AVX2
  if (!p.distorted) return classify_pinhole(p, tiles, vx0, vy0, vz0, vx1, vy1, vz1);
#endif
  // Camera-space corners of the box.
  double base[3], ex[3], ey[3], ez[3];
  for (std::size_t i = 0; i < 3; ++i) {
    base[i] = p.origin[i] + vx0 * p.step_x[i] + vy0 * p.step_y[i] + vz0 * p.step_z[i];
    ex[i] = (vx1 - vx0) * p.step_x[i];
    ey[i] = (vy1 - vy0) * p.step_y[i];
    ez[i] = (vz1 - vz0) * p.step_z[i];
  }
#if HULLCAP_CARVE_AVX2
  // The 8 corners in two registers: lanes = corners 0-3 (z0) and 4-7 (z1).
  const __m256d fx = _mm256_set_pd(1.0, 0.0, 1.0, 0.0), fy = _mm256_set_pd(1.0, 1.0, 0.0, 0.0);
  const auto corners = [&](std::size_t i, __m256d& lo, __m256d& hi) {
    lo = _mm256_add_pd(_mm256_set1_pd(base[i]),
                       _mm256_add_pd(_mm256_mul_pd(fx, _mm256_set1_pd(ex[i])),
                                     _mm256_mul_pd(fy, _mm256_set1_pd(ey[i]))));
    hi = _mm256_add_pd(lo, _mm256_set1_pd(ez[i]));
  };
  __m256d cx0, cx1, cy0, cy1, cz0, cz1;
  corners(0, cx0, cx1);
  corners(1, cy0, cy1);
  corners(2, cz0, cz1);
  const __m256d min_depth = _mm256_set1_pd(kMinDepth);
  // Depth is linear over the box: all corners in front => the whole box is.
  if (_mm256_movemask_pd(_mm256_and_pd(_mm256_cmp_pd(cz0, min_depth, _CMP_GT_OQ),
                                       _mm256_cmp_pd(cz1, min_depth, _CMP_GT_OQ))) != 0xF) {
    return Verdict::kMixed;
  }
  const __m256d one = _mm256_set1_pd(1.0);
  const __m256d inv0 = _mm256_div_pd(one, cz0), inv1 = _mm256_div_pd(one, cz1);
  const __m256d xn0 = _mm256_mul_pd(cx0, inv0), xn1 = _mm256_mul_pd(cx1, inv1);
  const __m256d yn0 = _mm256_mul_pd(cy0, inv0), yn1 = _mm256_mul_pd(cy1, inv1);
  const auto hmin = [](__m256d a, __m256d b) {
    const __m256d m = _mm256_min_pd(a, b);
    const __m128d h = _mm_min_pd(_mm256_castpd256_pd128(m), _mm256_extractf128_pd(m, 1));
    return _mm_cvtsd_f64(_mm_min_sd(h, _mm_unpackhi_pd(h, h)));
  };
  const auto hmax = [](__m256d a, __m256d b) {
    const __m256d m = _mm256_max_pd(a, b);
    const __m128d h = _mm_max_pd(_mm256_castpd256_pd128(m), _mm256_extractf128_pd(m, 1));
    return _mm_cvtsd_f64(_mm_max_sd(h, _mm_unpackhi_pd(h, h)));
  };
  const double xmin = hmin(xn0, xn1), xmax = hmax(xn0, xn1);
  const double ymin = hmin(yn0, yn1), ymax = hmax(yn0, yn1);
#else
  double czs[8], xs[8], ys[8];
  bool behind = false;
  for (int c = 0; c < 8; ++c) {
    const double fx = (c & 1) != 0 ? 1.0 : 0.0, fy = (c & 2) != 0 ? 1.0 : 0.0,
                 fz = (c & 4) != 0 ? 1.0 : 0.0;
    czs[c] = base[2] + fx * ex[2] + fy * ey[2] + fz * ez[2];
    xs[c] = base[0] + fx * ex[0] + fy * ey[0] + fz * ez[0];
    ys[c] = base[1] + fx * ex[1] + fy * ey[1] + fz * ez[1];
    behind |= !(czs[c] > kMinDepth);
  }
  // Depth is linear over the box: all corners in front => the whole box is.
  if (behind) return Verdict::kMixed;
  double xmin = xs[0] / czs[0], xmax = xmin, ymin = ys[0] / czs[0], ymax = ymin;
  for (int c = 1; c < 8; ++c) {
    const double inv = 1.0 / czs[c];
    const double xn = xs[c] * inv, yn = ys[c] * inv;
    xmin = dmin(xmin, xn);
    xmax = dmax(xmax, xn);
    ymin = dmin(ymin, yn);
    ymax = dmax(ymax, yn);
  }
#endif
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
  // Pad, and shift by the half pixel of round-half-up.
  pad(u);
  pad(v);
  u = u + Interval{0.5, 0.5};
  v = v + Interval{0.5, 0.5};
  return footprint(p, tiles, u, v);
}

// Classifies the pixels floor(u.lo) .. floor(u.hi) x floor(v.lo) ..
// floor(v.hi) (u, v: padded bounds of u + 0.5, v + 0.5) against the mask.
inline Verdict footprint(const CamParams& p, const MaskTileView& tiles, Interval u, Interval v) {
  // Pixel columns floor(u.lo) .. floor(u.hi); the comparisons below need no
  // floor, and truncation equals floor on the non-negative values converted.
  // The negated tests send NaN to "outside" as well.
  if (!(u.hi >= 0.0 && v.hi >= 0.0 && u.lo < p.width && v.lo < p.height)) {
    return Verdict::kOutside;
  }
  const bool in_image = u.lo >= 0.0 && v.lo >= 0.0 && u.hi < p.width && v.hi < p.height;
  const int x0 = u.lo < 0.0 ? 0 : static_cast<int>(u.lo);
  const int y0 = v.lo < 0.0 ? 0 : static_cast<int>(v.lo);
  const int x1 = u.hi >= p.width ? p.width - 1 : static_cast<int>(u.hi);
  const int y1 = v.hi >= p.height ? p.height - 1 : static_cast<int>(v.hi);
  return footprint_pixels(tiles, x0, y0, x1, y1, in_image);
}

// Classifies pixels x0 .. x1 x y0 .. y1 (inside the image) against the mask;
// in_image: the footprint before clipping to the image was inside it.
inline Verdict footprint_pixels(const MaskTileView& tiles, int x0, int y0, int x1, int y1,
                                bool in_image) {
  // Pixels outside the image carve, so only the part inside has to be empty.
  if (x1 - x0 < kPixelExactWidth && y1 - y0 < kPixelExactHeight) {
    bool none = false, all = false;
    pixel_rect(tiles, x0, y0, x1, y1, none, all);
    if (none) return Verdict::kOutside;
    if (in_image && all) return Verdict::kInside;
    return Verdict::kMixed;
  }
  if (none_in(tiles, x0, y0, x1, y1)) return Verdict::kOutside;
  if (in_image && all_in(tiles, x0, y0, x1, y1)) return Verdict::kInside;
  return Verdict::kMixed;
}

// Fast-path verdicts for the kLeaf voxels of a row in one camera: bit i of
// keep = centre i lands on a non-zero mask pixel; bit i of doubt = the fast
// arithmetic cannot be trusted for it and gold decides.
struct RowVerdict {
  std::uint32_t keep;
  std::uint32_t doubt;
};

#if HULLCAP_CARVE_AVX2

// One camera's constants, broadcast once per leaf.
struct RowConsts {
  __m256d lx, ly, lz;  // lane * step_x, metres
  __m256d fx, skew, cxh, fy, cyh;
  __m256d k1, k2, k3, p1, p2, p1x2, p2x2;
  __m256d w, h, wp1, hp1;
  __m128i pixel_stride;
  const std::uint32_t* pixels;
};

RowConsts row_consts(const CamParams& p, const MaskTileView& t) {
  RowConsts k;
  const __m256d lane = _mm256_set_pd(3.0, 2.0, 1.0, 0.0);
  k.lx = _mm256_mul_pd(lane, _mm256_set1_pd(p.step_x[0]));
  k.ly = _mm256_mul_pd(lane, _mm256_set1_pd(p.step_x[1]));
  k.lz = _mm256_mul_pd(lane, _mm256_set1_pd(p.step_x[2]));
  k.fx = _mm256_set1_pd(p.fx);
  k.skew = _mm256_set1_pd(p.skew);
  k.cxh = _mm256_set1_pd(p.cx + 0.5);
  k.fy = _mm256_set1_pd(p.fy);
  k.cyh = _mm256_set1_pd(p.cy + 0.5);
  k.k1 = _mm256_set1_pd(p.k1);
  k.k2 = _mm256_set1_pd(p.k2);
  k.k3 = _mm256_set1_pd(p.k3);
  k.p1 = _mm256_set1_pd(p.p1);
  k.p2 = _mm256_set1_pd(p.p2);
  k.p1x2 = _mm256_set1_pd(2.0 * p.p1);
  k.p2x2 = _mm256_set1_pd(2.0 * p.p2);
  k.w = _mm256_set1_pd(p.width);
  k.h = _mm256_set1_pd(p.height);
  k.wp1 = _mm256_set1_pd(p.width + 1.0);
  k.hp1 = _mm256_set1_pd(p.height + 1.0);
  k.pixel_stride = _mm_set1_epi32(t.pixel_stride);
  k.pixels = t.pixels;
  return k;
}

// Four voxels of a row in one AVX2 register of doubles (kLeaf == 4): centre
// (bx, by, bz) + lane * step_x in camera space.
template <bool kDistorted>
inline RowVerdict row_test(const RowConsts& k, double bx, double by, double bz) {
  static_assert(kLeaf == 4, "one AVX2 register of doubles per row");
  const __m256d one = _mm256_set1_pd(1.0);
  const __m256d cx = _mm256_add_pd(_mm256_set1_pd(bx), k.lx);
  const __m256d cy = _mm256_add_pd(_mm256_set1_pd(by), k.ly);
  const __m256d cz = _mm256_add_pd(_mm256_set1_pd(bz), k.lz);
  // Lanes at or behind the camera plane divide by zero or a negative depth
  // (no trap: exceptions are masked) and are doubtful anyway.
  const __m256d inv = _mm256_div_pd(one, cz);
  __m256d xn = _mm256_mul_pd(cx, inv), yn = _mm256_mul_pd(cy, inv);
  __m256d bad = _mm256_cmp_pd(cz, _mm256_set1_pd(kMinDepth), _CMP_NGT_UQ);
  if constexpr (kDistorted) {
    const __m256d x2 = _mm256_mul_pd(xn, xn), y2 = _mm256_mul_pd(yn, yn),
                  xy = _mm256_mul_pd(xn, yn);
    const __m256d r2 = _mm256_add_pd(x2, y2);
    bad = _mm256_or_pd(bad, _mm256_cmp_pd(r2, _mm256_set1_pd(kMaxFastR2), _CMP_NLE_UQ));
    __m256d radial = _mm256_add_pd(k.k2, _mm256_mul_pd(r2, k.k3));
    radial = _mm256_add_pd(k.k1, _mm256_mul_pd(r2, radial));
    radial = _mm256_add_pd(one, _mm256_mul_pd(r2, radial));
    const __m256d two = _mm256_set1_pd(2.0);
    const __m256d xd =
        _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(xn, radial), _mm256_mul_pd(k.p1x2, xy)),
                      _mm256_mul_pd(k.p2, _mm256_add_pd(r2, _mm256_mul_pd(two, x2))));
    const __m256d yd =
        _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(yn, radial),
                                    _mm256_mul_pd(k.p1, _mm256_add_pd(r2, _mm256_mul_pd(two, y2)))),
                      _mm256_mul_pd(k.p2x2, xy));
    xn = xd;
    yn = yd;
  }
  // Pixel = floor of these (round half up).
  const __m256d fu =
      _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(k.fx, xn), _mm256_mul_pd(k.skew, yn)), k.cxh);
  const __m256d fv = _mm256_add_pd(_mm256_mul_pd(k.fy, yn), k.cyh);
  const __m256d m1 = _mm256_set1_pd(-1.0);
  const __m256d near_image = _mm256_and_pd(
      _mm256_and_pd(_mm256_cmp_pd(fu, m1, _CMP_GE_OQ), _mm256_cmp_pd(fv, m1, _CMP_GE_OQ)),
      _mm256_and_pd(_mm256_cmp_pd(fu, k.wp1, _CMP_LE_OQ), _mm256_cmp_pd(fv, k.hp1, _CMP_LE_OQ)));
  // Distance to the nearest integer (a rounding boundary), both axes.
  const __m256d abs_mask = _mm256_castsi256_pd(_mm256_set1_epi64x(0x7fffffffffffffffLL));
  const __m256d du = _mm256_and_pd(
      abs_mask,
      _mm256_sub_pd(fu, _mm256_round_pd(fu, _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC)));
  const __m256d dv = _mm256_and_pd(
      abs_mask,
      _mm256_sub_pd(fv, _mm256_round_pd(fv, _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC)));
  const __m256d eps = _mm256_set1_pd(kRoundingEps);
  const __m256d rounding =
      _mm256_or_pd(_mm256_cmp_pd(du, eps, _CMP_LT_OQ), _mm256_cmp_pd(dv, eps, _CMP_LT_OQ));
  const auto doubt = static_cast<std::uint32_t>(
      _mm256_movemask_pd(_mm256_or_pd(bad, _mm256_and_pd(near_image, rounding))));
  const __m256d pu = _mm256_floor_pd(fu), pv = _mm256_floor_pd(fv);
  const __m256d zero = _mm256_setzero_pd();
  const __m256d inside = _mm256_and_pd(
      _mm256_and_pd(_mm256_cmp_pd(pu, zero, _CMP_GE_OQ), _mm256_cmp_pd(pu, k.w, _CMP_LT_OQ)),
      _mm256_and_pd(_mm256_cmp_pd(pv, zero, _CMP_GE_OQ), _mm256_cmp_pd(pv, k.h, _CMP_LT_OQ)));
  const std::uint32_t in_bits = static_cast<std::uint32_t>(_mm256_movemask_pd(inside)) & ~doubt;
  if (in_bits == 0) return {0, doubt};
  // Pixels outside the image read word 0 (ignored).
  const __m128i iu = _mm256_cvttpd_epi32(_mm256_and_pd(inside, pu));
  const __m128i iv = _mm256_cvttpd_epi32(_mm256_and_pd(inside, pv));
  const __m128i word_index =
      _mm_add_epi32(_mm_mullo_epi32(_mm_srli_epi32(iu, 5), k.pixel_stride), iv);
  const __m128i words = _mm_i32gather_epi32(reinterpret_cast<const int*>(k.pixels), word_index, 4);
  const __m128i bits = _mm_srlv_epi32(words, _mm_and_si128(iu, _mm_set1_epi32(31)));
  const auto on =
      static_cast<std::uint32_t>(_mm_movemask_ps(_mm_castsi128_ps(_mm_slli_epi32(bits, 31))));
  return {on & in_bits, doubt};
}

#else

struct RowConsts {
  const CamParams* p;
  const MaskTileView* t;
};

RowConsts row_consts(const CamParams& p, const MaskTileView& t) { return {&p, &t}; }

// The same computation, one voxel at a time.
template <bool kDistorted>
inline RowVerdict row_test(const RowConsts& k, double bx, double by, double bz) {
  const CamParams& p = *k.p;
  const MaskTileView& t = *k.t;
  std::uint32_t keep = 0, doubt = 0;
  for (int i = 0; i < kLeaf; ++i) {
    const double cx = bx + i * p.step_x[0], cy = by + i * p.step_x[1], cz = bz + i * p.step_x[2];
    const bool front = cz > kMinDepth;
    const double inv = 1.0 / (front ? cz : 1.0);
    double xn = cx * inv, yn = cy * inv;
    bool far_off_axis = false;
    if constexpr (kDistorted) {
      const double r2 = xn * xn + yn * yn;
      far_off_axis = !(r2 <= kMaxFastR2);
      const double radial = 1.0 + r2 * (p.k1 + r2 * (p.k2 + r2 * p.k3));
      const double xd = xn * radial + 2.0 * p.p1 * xn * yn + p.p2 * (r2 + 2.0 * xn * xn);
      const double yd = yn * radial + p.p1 * (r2 + 2.0 * yn * yn) + 2.0 * p.p2 * xn * yn;
      xn = xd;
      yn = yd;
    }
    const double u = p.fx * xn + p.skew * yn + p.cx + 0.5;
    const double v = p.fy * yn + p.cy + 0.5;
    if (!front || far_off_axis) {
      doubt |= 1U << i;
      continue;
    }
    // Far outside the image (or NaN): carved, no rounding doubt.
    if (!(u >= -1.0 && v >= -1.0 && u <= p.width + 1.0 && v <= p.height + 1.0)) continue;
    // floor(x) + 1 by truncation of a positive number.
    const double us = u + 1.0, vs = v + 1.0;
    const int iu1 = static_cast<int>(us), iv1 = static_cast<int>(vs);
    const double ru = us - iu1, rv = vs - iv1;
    if (ru < kRoundingEps || ru > 1.0 - kRoundingEps || rv < kRoundingEps ||
        rv > 1.0 - kRoundingEps) {
      doubt |= 1U << i;
      continue;
    }
    const int iu = iu1 - 1, iv = iv1 - 1;
    if (iu < 0 || iv < 0 || iu >= p.width || iv >= p.height) continue;
    const std::uint32_t word =
        t.pixels[static_cast<std::size_t>(iu >> 5) * static_cast<std::size_t>(t.pixel_stride) +
                 static_cast<std::size_t>(iv)];
    keep |= ((word >> (iu & 31)) & 1U) << i;
  }
  return {keep, doubt};
}

#endif

#if HULLCAP_CARVE_AVX2
// The float32 leaf path's error bound (see Traversal::camera_rows_f32):
// bound u, v (pixels) for values of magnitude at most mag[3] (U, V, W) with
// W >= wmin; ok only where it is below kMaxFloatBound.
struct FloatBound {
  double u = 0, v = 0;
  bool ok = false;
};

// 3 (|hx| + |hy| + |hz|): the most a leaf's centres differ from its first
// centre in component a.
inline double leaf_span(const CamParams& p, std::size_t a) {
  return 3.0 * (dabs(p.hom_x[a]) + dabs(p.hom_y[a]) + dabs(p.hom_z[a]));
}

inline FloatBound float_bound(const CamParams& p, const double* mag, double wmin) {
  constexpr double kUnit = 1.0 / 16777216.0;  // 2^-24
  const double ew = 4.0 * kUnit * mag[2];
  const double den = wmin - ew;
  if (!(den > kMinDepth)) return {};
  const auto bound = [&](double m, int side) {
    const double q1 = side + 3.0;  // Q + 1
    return 1.01 * ((4.0 * kUnit * m + q1 * ew) / den + 3.0 * kUnit * q1) + 1e-6;
  };
  const FloatBound b{bound(mag[0], p.width), bound(mag[1], p.height), true};
  if (!(b.u < kMaxFloatBound && b.v < kMaxFloatBound)) return {};
  return b;
}
#endif

#if HULLCAP_CARVE_AVX2
// An undistorted camera's per-frame constants for the float32 leaf path.
struct LeafConsts {
  __m256 lu, lv, lw;        // CamParams::hom_lanes
  __m256 eu, eu1, ev, ev1;  // the grid-wide bound E, 1 - E (where it is tight enough)
  __m256i width, height;    // with the sign bit flipped (unsigned compares)
  __m256i stride;           // MaskTileView::pixel_stride
};

inline LeafConsts leaf_consts(const CamParams& p, const MaskTileView& t, const FloatBound& g) {
  LeafConsts k;
  k.lu = _mm256_loadu_ps(p.hom_lanes[0].data());
  k.lv = _mm256_loadu_ps(p.hom_lanes[1].data());
  k.lw = _mm256_loadu_ps(p.hom_lanes[2].data());
  k.eu = _mm256_set1_ps(static_cast<float>(g.u));
  k.eu1 = _mm256_set1_ps(static_cast<float>(1.0 - g.u));
  k.ev = _mm256_set1_ps(static_cast<float>(g.v));
  k.ev1 = _mm256_set1_ps(static_cast<float>(1.0 - g.v));
  k.width = _mm256_set1_epi32(static_cast<int>(static_cast<std::uint32_t>(p.width) ^ 0x80000000U));
  k.height =
      _mm256_set1_epi32(static_cast<int>(static_cast<std::uint32_t>(p.height) ^ 0x80000000U));
  k.stride = _mm256_set1_epi32(t.pixel_stride);
  return k;
}
#endif

class Traversal {
 public:
  Traversal(const Frame& f, Counters& counters) : f_(f), counters_(counters) {
#if HULLCAP_CARVE_AVX2
    // The float leaf path's bound over the whole grid, per undistorted
    // camera: every value a leaf computes is within leaf_span of a voxel of
    // the grid, and |.| and W over the grid take their extremes at its 8
    // corners (affine in the voxel indices).
    for (int c = 0; c < f.cameras && c < 32; ++c) {
      const CamParams& p = f.params[static_cast<std::size_t>(c)];
      if (p.distorted) continue;
      cube_[static_cast<std::size_t>(c)] = cube_consts(p);
      double mag[3], wmin = 0;
      for (std::size_t a = 0; a < 3; ++a) {
        double hi = 0, lo = 0;
        for (int corner = 0; corner < 8; ++corner) {
          const double v = p.hom_origin[a] + ((corner & 1) != 0 ? f.nx - 1 : 0) * p.hom_x[a] +
                           ((corner & 2) != 0 ? f.ny - 1 : 0) * p.hom_y[a] +
                           ((corner & 4) != 0 ? f.nz - 1 : 0) * p.hom_z[a];
          hi = corner == 0 ? dabs(v) : dmax(hi, dabs(v));
          lo = corner == 0 ? v : dmin(lo, v);
        }
        mag[a] = hi + leaf_span(p, a);
        if (a == 2) wmin = lo - leaf_span(p, a);
      }
      grid_bound_[static_cast<std::size_t>(c)] = float_bound(p, mag, wmin);
      leaf_[static_cast<std::size_t>(c)] = leaf_consts(p, f.tiles[static_cast<std::size_t>(c)],
                                                       grid_bound_[static_cast<std::size_t>(c)]);
    }
#endif
  }

  void node(int x0, int y0, int z0, int size, std::uint32_t active) {
    const int x1 = imin(x0 + size, f_.nx), y1 = imin(y0 + size, f_.ny), z1 = imin(z0 + size, f_.nz);
    if (x0 >= x1 || y0 >= y1 || z0 >= z1) return;
    ++counters_.nodes;
    // A whole cube (not clipped by the grid) of an undistorted camera takes
    // classify_cube.
    [[maybe_unused]] const bool cube = x1 - x0 == size && y1 - y0 == size && z1 - z0 == size;
    const auto test = [&](int c) __attribute__((always_inline)) {
      const auto ci = static_cast<std::size_t>(c);
      const CamParams& p = f_.params[ci];
#if HULLCAP_CARVE_AVX2
      if (cube && !p.distorted) return classify_cube(cube_[ci], f_.tiles[ci], x0, y0, z0, size - 1);
#endif
      return classify(p, f_.tiles[ci], x0, y0, z0, x1 - 1, y1 - 1, z1 - 1);
    };
    // The camera that carved the last node is tried first: neighbouring
    // nodes tend to fall outside the same silhouette. (One call site, so
    // the test is inlined once.)
    std::uint32_t order = active;
    for (int c = ((active >> hint_) & 1U) != 0 ? hint_ : std::countr_zero(order); order != 0;
         c = std::countr_zero(order)) {
      const Verdict verdict = test(c);
      if (verdict == Verdict::kOutside) {
        hint_ = c;
        return;
      }
      if (verdict == Verdict::kInside) active &= ~(1U << c);
      order &= ~(1U << c);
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

 private:
  [[nodiscard]] std::uint32_t index(int x, int y, int z) const {
    return static_cast<std::uint32_t>(x + f_.nx * (y + f_.ny * z));
  }

  // ORs `bits` (n <= 64 consecutive voxels from linear index `first`) into
  // the occupancy words.
  void or_bits(std::uint32_t first, std::uint64_t bits, int n) {
    if (bits == 0) return;
    const std::uint32_t w = first >> 6;
    const unsigned shift = first & 63U;
    const bool spill = shift != 0 && static_cast<int>(shift) + n > 64;
    if (f_.atomic_words) {
      std::atomic_ref<std::uint64_t>(f_.words[w])
          .fetch_or(bits << shift, std::memory_order_relaxed);
      if (spill) {
        std::atomic_ref<std::uint64_t>(f_.words[w + 1])
            .fetch_or(bits >> (64U - shift), std::memory_order_relaxed);
      }
    } else {
      f_.words[w] |= bits << shift;
      if (spill) f_.words[w + 1] |= bits >> (64U - shift);
    }
  }

  void fill(int x0, int y0, int z0, int x1, int y1, int z1) {
    const int n = x1 - x0;
    if (!f_.atomic_words && f_.nx % 64 == 0 && (x0 & 63) + n <= 64) {
      // Every row's run lies in one word, at the same shift: one OR per row.
      const std::uint64_t bits = (n == 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << n) - 1)
                                 << (x0 & 63);
      const auto row_words = static_cast<std::size_t>(f_.nx / 64);
      for (int z = z0; z < z1; ++z) {
        std::uint64_t* w = f_.words + index(x0, y0, z) / 64;
        for (int y = y0; y < y1; ++y, w += row_words) *w |= bits;
      }
      return;
    }
    for (int z = z0; z < z1; ++z) {
      for (int y = y0; y < y1; ++y) {
        // Rows wider than 64 voxels are split into 64-voxel runs.
        for (int x = x0; x < x1; x += 64) {
          const int m = imin(64, x1 - x);
          const std::uint64_t bits = m == 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << m) - 1;
          or_bits(index(x, y, z), bits, m);
        }
      }
    }
  }

  // ORs a leaf's rows (alive[j + rows_y * k], bits from x0) into the
  // occupancy words (nx a multiple of 64, words not shared).
  [[gnu::always_inline]] void or_rows(int x0, int y0, int z0, int rows_y, int rows_z,
                                      const std::uint32_t* alive) {
    const unsigned shift = static_cast<unsigned>(x0 & 63);
    const auto row_words = static_cast<std::size_t>(f_.nx / 64);
    const std::size_t plane_words = row_words * static_cast<std::size_t>(f_.ny);
    std::uint64_t* w = f_.words + index(x0, y0, z0) / 64;
    for (int k = 0, r = 0; k < rows_z; ++k, w += plane_words) {
      for (int j = 0; j < rows_y; ++j, ++r) {
        w[static_cast<std::size_t>(j) * row_words] |= static_cast<std::uint64_t>(alive[r]) << shift;
      }
    }
  }

  void leaf(int x0, int y0, int z0, int x1, int y1, int z1, std::uint32_t active) {
    const int n = x1 - x0, rows_y = y1 - y0, rows = rows_y * (z1 - z0);
    const std::uint32_t all = (std::uint32_t{1} << n) - 1;
    std::uint32_t alive[kLeaf * kLeaf];
    for (int r = 0; r < rows; ++r) alive[r] = all;
    // The camera that carved or emptied last goes first, as in node().
    std::uint32_t order = active;
    for (int c = ((active >> hint_) & 1U) != 0 ? hint_ : std::countr_zero(order); order != 0;
         c = std::countr_zero(order)) {
      order &= ~(1U << c);
      const CamParams& p = f_.params[static_cast<std::size_t>(c)];
      int fast = -1;  // the float path's answer (any left), -1 where it does not apply
#if HULLCAP_CARVE_AVX2
      if (!p.distorted) {
        // The first camera of a whole 4^3 leaf sees every voxel alive.
        const bool first = order == (active & ~(1U << c)) && n == kLeaf;
        fast = camera_rows_f32(c, x0, y0, z0, rows_y, z1 - z0, first, alive);
      }
#endif
      const bool any = fast >= 0     ? fast != 0
                       : p.distorted ? camera_rows<true>(c, x0, y0, z0, rows_y, rows, alive)
                                     : camera_rows<false>(c, x0, y0, z0, rows_y, rows, alive);
      if (!any) {
        hint_ = c;  // tried first on the next node, as for a carving node
        return;
      }
    }
    const int rows_z = z1 - z0;
    if (!f_.atomic_words && f_.nx % 64 == 0) {
      // A leaf's rows (x0 a multiple of 4) never straddle a word; a whole
      // leaf's 16 rows with constant counts.
      if (rows_y == kLeaf && rows_z == kLeaf) {
        or_rows(x0, y0, z0, kLeaf, kLeaf, alive);
      } else {
        or_rows(x0, y0, z0, rows_y, rows_z, alive);
      }
      return;
    }
    for (int k = 0, r = 0; k < rows_z; ++k) {
      std::uint32_t first = index(x0, y0, z0 + k);
      for (int j = 0; j < rows_y; ++j, ++r, first += static_cast<std::uint32_t>(f_.nx)) {
        or_bits(first, alive[r], n);
      }
    }
  }

#if HULLCAP_CARVE_AVX2
  // The float32 leaf path of an undistorted camera: two rows of the leaf
  // (8 centres) per AVX2 register of floats, in homogeneous pixel
  // coordinates, u + 0.5 = U / W. A rigorous bound E on the float error of
  // u + 0.5 and v + 0.5 (below) holds for every centre of the leaf that
  // projects within [-Q, Q] (Q = image side + 2); a centre whose float
  // projection lies within E of an integer (a rounding boundary) is decided
  // by gold's arithmetic, so the result is still bit-identical to gold.
  // Returns 1 if a voxel is left, 0 if none, -1 where the bound is too loose
  // for the float path (then the double path runs).
  //
  // The bound, with e = 2^-24 (float's unit roundoff): the centres of the
  // leaf are (U0, V0, W0) + i hx + j hy + k hz, 0 <= i, j, k <= 3 (double,
  // ~1e-16 relative). Per row pair the float value is fl(fl(row) + fl(lane)),
  // three roundings of numbers of magnitude at most M = |U0| + 3 (|hx| + |hy|
  // + |hz|), so |Uf - U| <= eU = 4 e M_U, |Wf - W| <= eW = 4 e M_W, and W >=
  // Wmin = W0 - 3 (|hx| + |hy| + |hz|) (W's components), Wf >= Wmin - eW > 0.
  // q = fl(Uf * fl(1 / Wf)) (two roundings) then satisfies, for |q| <= Q,
  //   |q - U / W| <= (eU + (Q + 1) eW) / (Wmin - eW) + 3 e (Q + 1) =: E',
  // and E = 1.01 E' + 1e-6 px also covers the fraction q - floor(q) in float
  // (exact for |q| >= 1, one rounding on (-1, 0)) and gold's own arithmetic
  // (~1e-12 px). A centre with |q| > Q projects outside the image by more
  // than Q - E (the error grows at most linearly in |q|, with slope < E), so
  // carving it is right as long as E < 1; the path requires E < 1e-2.
  // first: the leaf is 4 voxels wide and every voxel still alive.
  int camera_rows_f32(int c, int x0, int y0, int z0, int rows_y, int rows_z, bool first,
                      std::uint32_t* alive) {
    // Whole leaves (the common case) with the row counts as constants, and
    // for the first camera no liveness to load or test.
    if (rows_y == kLeaf && rows_z == kLeaf) {
      return first ? camera_rows_f32_rows<true, true>(c, x0, y0, z0, kLeaf, kLeaf, alive)
                   : camera_rows_f32_rows<true, false>(c, x0, y0, z0, kLeaf, kLeaf, alive);
    }
    return camera_rows_f32_rows<false, false>(c, x0, y0, z0, rows_y, rows_z, alive);
  }

  template <bool kWhole, bool kAllAlive>
  int camera_rows_f32_rows(int c, int x0, int y0, int z0, int rows_y_any, int rows_z_any,
                           std::uint32_t* alive) {
    const int rows_y = kWhole ? kLeaf : rows_y_any, rows_z = kWhole ? kLeaf : rows_z_any;
    const CamParams& p = f_.params[static_cast<std::size_t>(c)];
    const MaskTileView& t = f_.tiles[static_cast<std::size_t>(c)];
    const CubeConsts& ck = cube_[static_cast<std::size_t>(c)];
    const __m256d ov = hom_at(ck, x0, y0, z0);  // [U, V, W, 0] of the first centre
    // The whole grid's bound where it is tight enough, else this leaf's.
    const FloatBound& g = grid_bound_[static_cast<std::size_t>(c)];
    double bu = g.u, bv = g.v;
    if (!g.ok) {
      alignas(32) double o[4];
      _mm256_store_pd(o, ov);
      double mag[3], span[3];
      for (std::size_t a = 0; a < 3; ++a) {
        span[a] = leaf_span(p, a);
        mag[a] = dabs(o[a]) + span[a];
      }
      const FloatBound b = float_bound(p, mag, o[2] - span[2]);
      if (!b.ok) return -1;
      bu = b.u;
      bv = b.v;
    }
    // The camera's constants (per frame), the bound's from this leaf where
    // the grid's is too loose.
    const LeafConsts* kp = &leaf_[static_cast<std::size_t>(c)];
    LeafConsts local;
    if (!g.ok) {
      local = *kp;
      local.eu = _mm256_set1_ps(static_cast<float>(bu));
      local.eu1 = _mm256_set1_ps(static_cast<float>(1.0 - bu));
      local.ev = _mm256_set1_ps(static_cast<float>(bv));
      local.ev1 = _mm256_set1_ps(static_cast<float>(1.0 - bv));
      kp = &local;
    }
    const LeafConsts& lk = *kp;
    const __m256 one = _mm256_set1_ps(1.0F);
    const __m256i low5 = _mm256_set1_epi32(31), sign = _mm256_set1_epi32(INT32_MIN);
    // The first centre of every row pair (j = 0, 2; k = 0 .. 3) in double,
    // rounded to float once: index 4 * (j / 2) + k.
    alignas(16) float base[3][8];
    const __m256d o_a[3] = {_mm256_permute4x64_pd(ov, 0x00), _mm256_permute4x64_pd(ov, 0x55),
                            _mm256_permute4x64_pd(ov, 0xAA)};
    for (std::size_t a = 0; a < 3; ++a) {
      _mm_store_ps(base[a], _mm256_cvtpd_ps(_mm256_add_pd(o_a[a], ck.kz[a])));
      _mm_store_ps(base[a] + 4, _mm256_cvtpd_ps(_mm256_add_pd(o_a[a], ck.kz2[a])));
    }
    std::uint32_t left = 0;
    std::int64_t tests = 0;
    // A whole leaf's 8 row pairs unrolled (constant offsets, no loop).
#pragma GCC unroll 4
    for (int k = 0; k < rows_z; ++k) {
#pragma GCC unroll 2
      for (int j = 0; j < rows_y; j += 2) {
        const int r0 = j + rows_y * k;
        const bool two = j + 1 < rows_y;
        const std::uint32_t live = kAllAlive ? 0xFFU : alive[r0] | (two ? alive[r0 + 1] << 4 : 0U);
        if (!kAllAlive && live == 0) continue;
        const int q = 2 * j + k;  // 4 * (j / 2) + k
        const __m256 U = _mm256_add_ps(_mm256_broadcast_ss(base[0] + q), lk.lu);
        const __m256 V = _mm256_add_ps(_mm256_broadcast_ss(base[1] + q), lk.lv);
        const __m256 W = _mm256_add_ps(_mm256_broadcast_ss(base[2] + q), lk.lw);
        const __m256 inv = _mm256_div_ps(one, W);
        const __m256 fu = _mm256_mul_ps(U, inv), fv = _mm256_mul_ps(V, inv);
        const __m256 pu = _mm256_floor_ps(fu), pv = _mm256_floor_ps(fv);
        const __m256 ru = _mm256_sub_ps(fu, pu), rv = _mm256_sub_ps(fv, pv);
        const __m256 near = _mm256_or_ps(_mm256_or_ps(_mm256_cmp_ps(ru, lk.eu, _CMP_LT_OQ),
                                                      _mm256_cmp_ps(ru, lk.eu1, _CMP_GT_OQ)),
                                         _mm256_or_ps(_mm256_cmp_ps(rv, lk.ev, _CMP_LT_OQ),
                                                      _mm256_cmp_ps(rv, lk.ev1, _CMP_GT_OQ)));
        const std::uint32_t doubt = static_cast<std::uint32_t>(_mm256_movemask_ps(near)) & live;
        // Pixel indices (floor); beyond int (or NaN) they convert to
        // INT32_MIN, outside the image like every negative one: inside is
        // 0 <= i < side as unsigned, a signed compare with the sign bits
        // flipped.
        const __m256i iu = _mm256_cvttps_epi32(pu), iv = _mm256_cvttps_epi32(pv);
        const __m256i inside =
            _mm256_and_si256(_mm256_cmpgt_epi32(lk.width, _mm256_xor_si256(iu, sign)),
                             _mm256_cmpgt_epi32(lk.height, _mm256_xor_si256(iv, sign)));
        // No branch on inside (it is data-dependent at the silhouette's
        // edge): a masked gather, pixels outside the image read as 0.
        const __m256i word_index =
            _mm256_add_epi32(_mm256_mullo_epi32(_mm256_srli_epi32(iu, 5), lk.stride), iv);
        const __m256i words = _mm256_mask_i32gather_epi32(
            _mm256_setzero_si256(), reinterpret_cast<const int*>(t.pixels), word_index, inside, 4);
        const __m256i bits = _mm256_srlv_epi32(words, _mm256_and_si256(iu, low5));
        std::uint32_t keep = static_cast<std::uint32_t>(_mm256_movemask_ps(
                                 _mm256_castsi256_ps(_mm256_slli_epi32(bits, 31)))) &
                             live & ~doubt;
        tests += two ? 2 * kLeaf : kLeaf;
        // Gold's arithmetic for the doubtful ones: bit-identity rests on this.
        for (std::uint32_t d = doubt; d != 0; d &= d - 1) {
          const int l = std::countr_zero(d);
          ++counters_.exact_tests;
          if (f_.exact(f_.exact_context, c, x0 + (l & 3), y0 + j + (l >> 2), z0 + k)) {
            keep |= 1U << l;
          }
        }
        alive[r0] = keep & 0xFU;
        if (two) alive[r0 + 1] = keep >> 4;
        left |= keep;
      }
    }
    counters_.leaf_tests += tests;
    return left != 0 ? 1 : 0;
  }
#endif

  // Tests the alive voxels of a leaf's rows against camera c; returns false
  // when none is left.
  template <bool kDistorted>
  bool camera_rows(int c, int x0, int y0, int z0, int rows_y, int rows, std::uint32_t* alive) {
    const CamParams& p = f_.params[static_cast<std::size_t>(c)];
    const RowConsts k = row_consts(p, f_.tiles[static_cast<std::size_t>(c)]);
    std::uint32_t left = 0;
    for (int r = 0; r < rows; ++r) {
      const std::uint32_t live = alive[r];
      if (live == 0) continue;
      const int y = y0 + (rows_y == kLeaf ? (r & (kLeaf - 1)) : r % rows_y);
      const int z = z0 + (rows_y == kLeaf ? (r >> 2) : r / rows_y);
      const double bx = p.origin[0] + x0 * p.step_x[0] + y * p.step_y[0] + z * p.step_z[0];
      const double by = p.origin[1] + x0 * p.step_x[1] + y * p.step_y[1] + z * p.step_z[1];
      const double bz = p.origin[2] + x0 * p.step_x[2] + y * p.step_y[2] + z * p.step_z[2];
      const RowVerdict v = row_test<kDistorted>(k, bx, by, bz);
      counters_.leaf_tests += kLeaf;  // a row is computed whole
      std::uint32_t keep = v.keep & live;
      // Gold's arithmetic for the doubtful ones: bit-identity rests on this.
      for (std::uint32_t d = v.doubt & live; d != 0; d &= d - 1) {
        const int i = std::countr_zero(d);
        ++counters_.exact_tests;
        if (f_.exact(f_.exact_context, c, x0 + i, y, z)) keep |= 1U << i;
      }
      alive[r] = keep;
      left |= keep;
    }
    return left != 0;
  }

  const Frame& f_;
  Counters& counters_;
  int hint_ = 0;  // camera that carved the last node
#if HULLCAP_CARVE_AVX2
  FloatBound grid_bound_[32] = {};
  CubeConsts cube_[32];  // per undistorted camera
  LeafConsts leaf_[32];  // per undistorted camera
#endif
};

}  // namespace

void pixels_exact(const MaskTileView& t, int x0, int y0, int x1, int y1, bool& none, bool& all) {
  pixel_rect(t, x0, y0, x1, y1, none, all);
}

#if !HULLCAP_CARVE_AVX2
bool tiles_none(const MaskTileView& t, int x0, int y0, int x1, int y1) {
  return none_in(t, x0, y0, x1, y1);
}
bool tiles_all(const MaskTileView& t, int x0, int y0, int x1, int y1) {
  return all_in(t, x0, y0, x1, y1);
}
#endif

void carve_items(const Frame& frame, int first, int last, Counters& counters) {
  const std::uint32_t all_cameras =
      frame.cameras >= 32 ? ~std::uint32_t{0} : (std::uint32_t{1} << frame.cameras) - 1;
  Traversal t(frame, counters);
  const int runs = frame.runs();
  for (int item = first; item < last; ++item) {
    const int ir = item % runs, iy = (item / runs) % frame.by, iz = item / (runs * frame.by);
    const int end = imin(frame.bx, (ir + 1) * frame.run);
    for (int ix = ir * frame.run; ix < end; ++ix) {
      t.node(ix * frame.block, iy * frame.block, iz * frame.block, frame.block, all_cameras);
    }
  }
}

}  // namespace hullcap::carve_kernel::HULLCAP_CARVE_ISA
