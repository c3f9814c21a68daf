#include "actors/visibility/cpu_visibility.hpp"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define HULLCAP_VISIBILITY_AVX2 1
#endif

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <limits>
#include <type_traits>

namespace hullcap {

namespace {

// An empty item-buffer pixel. A key is (depth bits << 32) | id with a depth
// that is a positive float (finite or +inf), so every key is below 2^63 and
// below this value, and keys order the same as signed or unsigned integers
// (the AVX2 splat compares them as signed).
constexpr std::uint64_t kEmptyPixel = std::uint64_t{0x7fffffffffffffff};
constexpr std::int32_t kNoPixel = -1;
// Words after an item buffer's last pixel: the AVX2 splat loads 4 pixels
// from a footprint row's first, past the row's end (it stores only inside).
constexpr std::size_t kBufferPad = 4;

// seen[c][s]: what camera c says of surface voxel s.
constexpr std::uint8_t kUnseen = 0;
constexpr std::uint8_t kSeen = 1;         // seen; on skin (or no skin masks)
constexpr std::uint8_t kSeenNotSkin = 3;  // seen; not on skin, so s is not a skin voxel

// One surface voxel's square in one item buffer: rows y0..y1, columns x0..x1
// (inside the buffer, not empty), and its (depth, id) key.
struct Footprint {
  std::int32_t x0, x1, y0, y1;
  std::uint64_t key;
};
constexpr std::size_t kFootprintBatch = 256;

void splat_portable(const Footprint* f, std::size_t n, std::uint64_t* buf, int bw) {
  for (std::size_t i = 0; i < n; ++i) {
    const Footprint fp = f[i];
    std::uint64_t* row = buf + static_cast<std::ptrdiff_t>(fp.y0) * bw + fp.x0;
    const int w = fp.x1 - fp.x0 + 1;
    for (int y = fp.y0; y <= fp.y1; ++y, row += bw) {
      for (int x = 0; x < w; ++x) row[x] = std::min(row[x], fp.key);
    }
  }
}

#if defined(HULLCAP_VISIBILITY_AVX2)
// The same minimum, 4 pixels of a footprint row per instruction: a masked
// store writes the lanes where the key is smaller; the load reads up to 3
// pixels past the footprint (the buffer has kBufferPad spare words).
[[gnu::target("avx2")]] void splat_avx2(const Footprint* f, std::size_t n, std::uint64_t* buf,
                                        int bw) {
  const __m256i lane = _mm256_setr_epi64x(0, 1, 2, 3);
  for (std::size_t i = 0; i < n; ++i) {
    const Footprint fp = f[i];
    const __m256i key = _mm256_set1_epi64x(static_cast<long long>(fp.key));
    const int rows = fp.y1 - fp.y0 + 1;
    std::uint64_t* col = buf + static_cast<std::ptrdiff_t>(fp.y0) * bw + fp.x0;
    int left = fp.x1 - fp.x0 + 1;
    do {
      const __m256i in = _mm256_cmpgt_epi64(_mm256_set1_epi64x(left), lane);
      std::uint64_t* p = col;
      int y = rows;
      do {
        const __m256i old = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p));
        const __m256i take = _mm256_and_si256(_mm256_cmpgt_epi64(old, key), in);
        _mm256_maskstore_epi64(reinterpret_cast<long long*>(p), take, key);
        p += bw;
      } while (--y > 0);
      left -= 4;
      col += 4;
    } while (left > 0);
  }
}

// A camera's constants for the footprint arithmetic (the scalar loop's).
struct SquareConstants {
  double fx, skew, cx, fy, cy;    // K
  double width, height;           // image, pixels
  double half_fx, half_fy;        // half the splat's side x focal, metre-pixels
  double ds, inv_ds;              // downsampling factor and its inverse
  double bw, last_x, bh, last_y;  // item buffer: size, last column / row
  int image_width, buffer_width, buffer_height;
  bool pow2;  // ds is a power of two: x / ds = x * inv_ds
};

// The scalar loop's footprint arithmetic, 4 centres per instruction: the
// same IEEE operations in the same order (no FMA in this function),
// comparisons for the same branches. pz: n camera-frame depths (n a multiple
// of 4; padding has pz = 0); px / py: the centres' camera-frame x and y, or,
// when normalised, their normalised (distorted) coordinates already; ids
// first_id on. Writes pix[0..n) and the footprints, returns how many; rect:
// the written rectangle [x0, y0, x1, y1], widened.
[[gnu::target("avx2")]] std::size_t squares_avx2(const SquareConstants& k, const double* px,
                                                 const double* py, const double* pz, std::size_t n,
                                                 bool normalised, std::uint32_t first_id,
                                                 std::int32_t* pix, Footprint* out, int* rect) {
  const __m256d near = _mm256_set1_pd(1e-9), half = _mm256_set1_pd(0.5), zero = _mm256_setzero_pd(),
                one = _mm256_set1_pd(1.0),
                inf = _mm256_set1_pd(std::numeric_limits<double>::infinity()),
                sign = _mm256_set1_pd(-0.0);
  const __m256d fx = _mm256_set1_pd(k.fx), skew = _mm256_set1_pd(k.skew), cx = _mm256_set1_pd(k.cx),
                fy = _mm256_set1_pd(k.fy), cy = _mm256_set1_pd(k.cy);
  const __m256d width = _mm256_set1_pd(k.width), height = _mm256_set1_pd(k.height);
  const __m256d half_fx = _mm256_set1_pd(k.half_fx), half_fy = _mm256_set1_pd(k.half_fy);
  const __m256d ds = _mm256_set1_pd(k.ds), inv_ds = _mm256_set1_pd(k.inv_ds);
  const __m256d bw = _mm256_set1_pd(k.bw), last_x = _mm256_set1_pd(k.last_x),
                bh = _mm256_set1_pd(k.bh), last_y = _mm256_set1_pd(k.last_y);
  const __m128i image_width = _mm_set1_epi32(k.image_width), no_pixel = _mm_set1_epi32(kNoPixel);
  int rx0 = rect[0], ry0 = rect[1], rx1 = rect[2], ry1 = rect[3];  // in registers
  std::size_t count = 0;
  for (std::size_t i = 0; i < n; i += 4) {
    const __m256d x = _mm256_loadu_pd(px + i), y = _mm256_loadu_pd(py + i),
                  z = _mm256_loadu_pd(pz + i);
    // p.z() <= 1e-9 is skipped; a NaN depth gives a non-finite u below.
    const __m256d front = _mm256_cmp_pd(z, near, _CMP_GT_OQ);
    const __m256d nx = normalised ? x : _mm256_div_pd(x, z);
    const __m256d ny = normalised ? y : _mm256_div_pd(y, z);
    const __m256d u =
        _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(fx, nx), _mm256_mul_pd(skew, ny)), cx);
    const __m256d v = _mm256_add_pd(_mm256_mul_pd(fy, ny), cy);
    const __m256d finite = _mm256_and_pd(_mm256_cmp_pd(_mm256_andnot_pd(sign, u), inf, _CMP_LT_OQ),
                                         _mm256_cmp_pd(_mm256_andnot_pd(sign, v), inf, _CMP_LT_OQ));
    const __m256d valid = _mm256_and_pd(front, finite);
    const __m256d au = _mm256_add_pd(u, half), av = _mm256_add_pd(v, half);
    const __m256d in_image = _mm256_and_pd(
        _mm256_and_pd(_mm256_cmp_pd(au, zero, _CMP_GE_OQ), _mm256_cmp_pd(av, zero, _CMP_GE_OQ)),
        _mm256_and_pd(_mm256_cmp_pd(au, width, _CMP_LT_OQ), _mm256_cmp_pd(av, height, _CMP_LT_OQ)));
    const int pix_bits = _mm256_movemask_pd(_mm256_and_pd(valid, in_image));
    {
      // Lanes outside the image are converted too, then replaced.
      const __m128i iu = _mm256_cvttpd_epi32(_mm256_and_pd(au, in_image));
      const __m128i iv = _mm256_cvttpd_epi32(_mm256_and_pd(av, in_image));
      const __m128i at = _mm_add_epi32(_mm_mullo_epi32(iv, image_width), iu);
      const __m128i lane_bit = _mm_setr_epi32(1, 2, 4, 8);
      const __m128i take =
          _mm_cmpeq_epi32(_mm_and_si128(_mm_set1_epi32(pix_bits), lane_bit), lane_bit);
      _mm_storeu_si128(reinterpret_cast<__m128i*>(pix + i), _mm_blendv_epi8(no_pixel, at, take));
    }
    const __m256d ub =
        _mm256_sub_pd(k.pow2 ? _mm256_mul_pd(au, inv_ds) : _mm256_div_pd(au, ds), half);
    const __m256d vb =
        _mm256_sub_pd(k.pow2 ? _mm256_mul_pd(av, inv_ds) : _mm256_div_pd(av, ds), half);
    const __m256d zds = _mm256_mul_pd(z, ds);
    const __m256d ru = _mm256_div_pd(half_fx, zds), rv = _mm256_div_pd(half_fy, zds);
    const __m256d xlo = _mm256_add_pd(_mm256_sub_pd(ub, ru), half);
    const __m256d xhi = _mm256_add_pd(_mm256_add_pd(ub, ru), half);
    const __m256d ylo = _mm256_add_pd(_mm256_sub_pd(vb, rv), half);
    const __m256d yhi = _mm256_add_pd(_mm256_add_pd(vb, rv), half);
    const __m256d off = _mm256_or_pd(
        _mm256_or_pd(_mm256_cmp_pd(xlo, bw, _CMP_GE_OQ), _mm256_cmp_pd(xhi, zero, _CMP_LT_OQ)),
        _mm256_or_pd(_mm256_cmp_pd(ylo, bh, _CMP_GE_OQ), _mm256_cmp_pd(yhi, zero, _CMP_LT_OQ)));
    int bits = _mm256_movemask_pd(_mm256_andnot_pd(off, valid));
    if (bits == 0) continue;
    // max(0, floor(lo)) and min(last, floor(hi)) as in the scalar loop.
    const __m128i x0 =
        _mm256_cvttpd_epi32(_mm256_blendv_pd(zero, xlo, _mm256_cmp_pd(xlo, one, _CMP_GE_OQ)));
    const __m128i x1 =
        _mm256_cvttpd_epi32(_mm256_blendv_pd(last_x, xhi, _mm256_cmp_pd(xhi, last_x, _CMP_LT_OQ)));
    const __m128i y0 =
        _mm256_cvttpd_epi32(_mm256_blendv_pd(zero, ylo, _mm256_cmp_pd(ylo, one, _CMP_GE_OQ)));
    const __m128i y1 =
        _mm256_cvttpd_epi32(_mm256_blendv_pd(last_y, yhi, _mm256_cmp_pd(yhi, last_y, _CMP_LT_OQ)));
    const __m128i empty = _mm_or_si128(_mm_cmpgt_epi32(x0, x1), _mm_cmpgt_epi32(y0, y1));
    bits &= ~_mm_movemask_ps(_mm_castsi128_ps(empty));
    const __m128i depth = _mm_castps_si128(_mm256_cvtpd_ps(z));
    alignas(16) std::int32_t lx0[4], lx1[4], ly0[4], ly1[4];
    alignas(16) std::uint32_t ld[4];
    _mm_store_si128(reinterpret_cast<__m128i*>(lx0), x0);
    _mm_store_si128(reinterpret_cast<__m128i*>(lx1), x1);
    _mm_store_si128(reinterpret_cast<__m128i*>(ly0), y0);
    _mm_store_si128(reinterpret_cast<__m128i*>(ly1), y1);
    _mm_store_si128(reinterpret_cast<__m128i*>(ld), depth);
    while (bits != 0) {
      const int l = std::countr_zero(static_cast<unsigned>(bits));
      bits &= bits - 1;
      rx0 = std::min(rx0, lx0[l]);
      ry0 = std::min(ry0, ly0[l]);
      rx1 = std::max(rx1, lx1[l]);
      ry1 = std::max(ry1, ly1[l]);
      const std::uint64_t id = first_id + static_cast<std::uint32_t>(i) + static_cast<unsigned>(l);
      out[count++] = Footprint{lx0[l], lx1[l], ly0[l], ly1[l], (std::uint64_t{ld[l]} << 32) | id};
    }
  }
  rect[0] = rx0;
  rect[1] = ry0;
  rect[2] = rx1;
  rect[3] = ry1;
  return count;
}
#endif

using SplatFn = void (*)(const Footprint*, std::size_t, std::uint64_t*, int);

SplatFn choose_splat(bool portable) {
#if defined(HULLCAP_VISIBILITY_AVX2)
  static const bool have_avx2 = __builtin_cpu_supports("avx2");
  if (have_avx2 && !portable) return splat_avx2;
#endif
  (void)portable;
  return splat_portable;
}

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
  SplatFn splat = splat_portable;
  bool vector_squares = false;                     // undistorted cameras' squares by squares_avx2
  std::vector<Eigen::Vector3d> centres;            // of the surface voxels, world metres
  std::vector<std::vector<std::uint64_t>> buffer;  // per camera: (depth bits << 32) | surface id
  std::vector<cv::Size> buffer_size;               // per camera: item-buffer size, pixels
  std::vector<std::vector<std::uint8_t>> seen;     // per camera, per surface voxel: kUnseen..
  std::vector<std::vector<std::int32_t>> pixel;    // per camera, per surface voxel: v * w + u
  std::vector<std::uint8_t> state;                 // per surface voxel: OR of seen over cameras
};

CpuVisibility::CpuVisibility(const VisibilityOptions& options, bool portable)
    : options_(options), impl_(std::make_unique<Impl>()) {
  options_.check();
  if (options_.threads > 0) impl_->arena = std::make_unique<tbb::task_arena>(options_.threads);
  impl_->splat = choose_splat(portable);
#if defined(HULLCAP_VISIBILITY_AVX2)
  impl_->vector_squares = impl_->splat == splat_avx2;
#endif
}

CpuVisibility::~CpuVisibility() = default;

bool CpuVisibility::uses_avx2() const {
#if defined(HULLCAP_VISIBILITY_AVX2)
  return impl_->splat == splat_avx2;
#else
  return false;
#endif
}

void CpuVisibility::compute(const Rig& rig, const Occupancy& hull,
                            const std::vector<cv::Mat>& skin_masks, ReconstructionSets& out) {
  check_skin_masks(rig, skin_masks);
  const GridSpec& g = hull.spec();
  const auto ncam = static_cast<std::size_t>(rig.size());
  out.grid = g;
  out.hull = hull;
  surface_voxels(hull, out.surface);
  out.visible.clear();
  out.skin.clear();
  out.seen_by.resize(ncam);
  for (auto& s : out.seen_by) s.clear();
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
  // x / ds and x * (1 / ds) are the same double when ds is a power of two
  // (both the correctly rounded x 2^-k).
  const bool ds_pow2 = std::has_single_bit(static_cast<unsigned>(ds));
  const double inv_ds = 1.0 / ds, ds_d = ds;
  const bool with_skin = !skin_masks.empty();

  auto render = [&](std::size_t c) {
    const Camera& cam = rig.cameras[c];
    const int bw = (cam.width + ds - 1) / ds, bh = (cam.height + ds - 1) / ds;
    auto& buf = m.buffer[c];
    // Buffers stay allocated and empty between frames: only the rectangle
    // written is read back and cleared, not the whole image.
    if (m.buffer_size[c] != cv::Size(bw, bh)) {
      buf.assign(static_cast<std::size_t>(bw) * static_cast<std::size_t>(bh) + kBufferPad,
                 kEmptyPixel);
      m.buffer_size[c] = cv::Size(bw, bh);
    }
    int rx0 = bw, ry0 = bh, rx1 = -1, ry1 = -1;
    auto& seen = m.seen[c];
    seen.assign(ns, kUnseen);
    auto& pix = m.pixel[c];
    pix.resize(ns + 4);  // squares_avx2 writes whole groups of 4
    const Eigen::Matrix3d& R = cam.R;
    const double fx = cam.K(0, 0), skew = cam.K(0, 1), cx = cam.K(0, 2), fy = cam.K(1, 1),
                 cy = cam.K(1, 2);
    const bool distorted = cam.has_distortion();
    const double half = 0.5 * options_.footprint_scale * diagonal;
    // half * fx / (z ds) evaluates (half * fx) first: the same product once.
    const double half_fx = half * fx, half_fy = half * fy;
    const double width = cam.width, height = cam.height;
    const double bw_d = bw, last_x = bw - 1.0, bh_d = bh, last_y = bh - 1.0;
    std::array<Footprint, kFootprintBatch> batch;
    std::size_t nb = 0;
    // The voxel loop with the lens model and the downsampling's division
    // chosen outside it.
    auto project = [&](auto distorted_c, auto pow2_c) {
      constexpr bool kDistorted = decltype(distorted_c)::value;
      constexpr bool kPow2 = decltype(pow2_c)::value;
      for (std::size_t s = 0; s < ns; ++s) {
        const Eigen::Vector3d p = R * m.centres[s] + cam.t;
        pix[s] = kNoPixel;
        if (p.z() <= 1e-9) continue;
        Eigen::Vector2d n(p.x() / p.z(), p.y() / p.z());
        if constexpr (kDistorted) n = cam.distort(n);
        const double u = fx * n.x() + skew * n.y() + cx;
        const double v = fy * n.y() + cy;
        if (!std::isfinite(u) || !std::isfinite(v)) continue;
        // Round half up: floor(a) is in [0, n) iff a is, and is then (int) a.
        const double au = u + 0.5, av = v + 0.5;
        if (au >= 0 && av >= 0 && au < width && av < height) {
          pix[s] = static_cast<std::int32_t>(av) * cam.width + static_cast<std::int32_t>(au);
        }
        // Square footprint in item-buffer pixels (centres at integers):
        // columns max(0, floor(lo)) .. min(bw - 1, floor(hi)) without floor
        // (floor(lo) <= 0 iff lo < 1, floor(hi) < bw - 1 iff hi < bw - 1,
        // both empty when lo >= bw or hi < 0; a NaN takes the clamp, as
        // std::max / std::min with it second do).
        const double ub = (kPow2 ? au * inv_ds : au / ds_d) - 0.5;
        const double vb = (kPow2 ? av * inv_ds : av / ds_d) - 0.5;
        const double zds = p.z() * ds_d;
        const double ru = half_fx / zds, rv = half_fy / zds;
        const double xlo = ub - ru + 0.5, xhi = ub + ru + 0.5;
        const double ylo = vb - rv + 0.5, yhi = vb + rv + 0.5;
        if (xlo >= bw_d || xhi < 0 || ylo >= bh_d || yhi < 0) continue;
        const int x0 = xlo >= 1 ? static_cast<int>(xlo) : 0;
        const int x1 = xhi < last_x ? static_cast<int>(xhi) : bw - 1;
        const int y0 = ylo >= 1 ? static_cast<int>(ylo) : 0;
        const int y1 = yhi < last_y ? static_cast<int>(yhi) : bh - 1;
        if (x0 > x1 || y0 > y1) continue;
        rx0 = std::min(rx0, x0);
        rx1 = std::max(rx1, x1);
        ry0 = std::min(ry0, y0);
        ry1 = std::max(ry1, y1);
        const auto depth = std::bit_cast<std::uint32_t>(static_cast<float>(p.z()));
        const std::uint64_t key = (std::uint64_t{depth} << 32) | static_cast<std::uint64_t>(s);
        batch[nb++] = Footprint{x0, x1, y0, y1, key};
        if (nb == kFootprintBatch) {
          m.splat(batch.data(), nb, buf.data(), bw);
          nb = 0;
        }
      }
    };
    using Yes = std::true_type;
    using No = std::false_type;
    if (m.vector_squares) {
#if defined(HULLCAP_VISIBILITY_AVX2)
      // Centres in the camera frame by the same Eigen expression (and a
      // distorted camera's normalised coordinates by the same calls), then
      // the rest of the loop 4 centres at a time.
      const SquareConstants k{fx,      skew,      cx,   fy,     cy,     width,  height,
                              half_fx, half_fy,   ds_d, inv_ds, bw_d,   last_x, bh_d,
                              last_y,  cam.width, bw,   bh,     ds_pow2};
      alignas(32) std::array<double, kFootprintBatch> bx, by, bz;
      int rect[4] = {rx0, ry0, rx1, ry1};
      for (std::size_t s0 = 0; s0 < ns; s0 += kFootprintBatch) {
        const std::size_t n = std::min(kFootprintBatch, ns - s0);
        if (distorted) {
          for (std::size_t i = 0; i < n; ++i) {
            const Eigen::Vector3d p = R * m.centres[s0 + i] + cam.t;
            Eigen::Vector2d nn(p.x() / p.z(), p.y() / p.z());
            if (!(p.z() <= 1e-9)) nn = cam.distort(nn);  // as the scalar loop: skipped otherwise
            bx[i] = nn.x();
            by[i] = nn.y();
            bz[i] = p.z();
          }
        } else {
          for (std::size_t i = 0; i < n; ++i) {
            const Eigen::Vector3d p = R * m.centres[s0 + i] + cam.t;
            bx[i] = p.x();
            by[i] = p.y();
            bz[i] = p.z();
          }
        }
        const std::size_t n4 = (n + 3) & ~std::size_t{3};
        for (std::size_t i = n; i < n4; ++i) bx[i] = by[i] = bz[i] = 0;  // skipped: z <= 1e-9
        nb = squares_avx2(k, bx.data(), by.data(), bz.data(), n4, distorted,
                          static_cast<std::uint32_t>(s0), pix.data() + s0, batch.data(), rect);
        m.splat(batch.data(), nb, buf.data(), bw);
        nb = 0;
      }
      rx0 = rect[0];
      ry0 = rect[1];
      rx1 = rect[2];
      ry1 = rect[3];
#endif
    } else if (distorted) {
      ds_pow2 ? project(Yes{}, Yes{}) : project(Yes{}, No{});
    } else {
      ds_pow2 ? project(No{}, Yes{}) : project(No{}, No{});
    }
    m.splat(batch.data(), nb, buf.data(), bw);
    for (int y = ry0; y <= ry1; ++y) {
      std::uint64_t* row = &buf[static_cast<std::size_t>(y) * static_cast<std::size_t>(bw)];
      for (int x = rx0; x <= rx1; ++x) {
        const std::uint64_t key = row[x];
        if (key != kEmptyPixel) seen[key & 0xffffffffU] = kSeen;
        row[x] = kEmptyPixel;
      }
    }
    // This camera's visible voxels, ascending, and whether each lies on skin.
    auto& seen_by = out.seen_by[c];
    const cv::Mat* skin = with_skin ? &skin_masks[c] : nullptr;
    for (std::size_t s = 0; s < ns; ++s) {
      if (seen[s] == kUnseen) continue;
      seen_by.push_back(out.surface[s]);
      if (skin != nullptr) {
        const std::int32_t p = pix[s];
        const int w = cam.width;
        if (p == kNoPixel || skin->at<std::uint8_t>(p / w, p % w) == 0) seen[s] = kSeenNotSkin;
      }
    }
  };
  auto run = [&] { tbb::parallel_for(std::size_t{0}, ncam, render); };
  if (m.arena) {
    m.arena->execute(run);
  } else {
    run();
  }

  // Visible: seen by some camera; skin: and on skin in every camera that sees it.
  m.state.assign(ns, kUnseen);
  for (std::size_t c = 0; c < ncam; ++c) {
    const std::uint8_t* seen = m.seen[c].data();
    std::uint8_t* state = m.state.data();
    for (std::size_t s = 0; s < ns; ++s) state[s] |= seen[s];
  }
  for (std::size_t s = 0; s < ns; ++s) {
    const std::uint8_t st = m.state[s];
    if (st == kUnseen) continue;
    out.visible.push_back(out.surface[s]);
    if (with_skin && st == kSeen) out.skin.push_back(out.surface[s]);
  }
}

}  // namespace hullcap
