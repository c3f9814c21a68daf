#include "actors/carving/mask_tiles.hpp"

#include "actors/carving/carve_kernel.hpp"

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#endif

#include <algorithm>
#include <cstring>

namespace hullcap {

namespace {

constexpr int kTile = 1 << MaskTiles::kTileShift;
static_assert(MaskTiles::kTileShift == 2, "tile bits are gathered from 4-pixel groups");

// 32 pixels of a row as bits (bit i = pixel i non-zero), 8 bytes at a time:
// the high bit of each byte is set iff the byte is non-zero (no carries
// across bytes), then the eight high bits are gathered by one multiply.
std::uint32_t pixel_bits_portable(const std::uint8_t* p, int n) {
  std::uint8_t buf[32] = {};
  std::memcpy(buf, p, static_cast<std::size_t>(n));
  std::uint32_t bits = 0;
  for (int b = 0; b < 4; ++b) {
    std::uint64_t w;
    std::memcpy(&w, buf + 8 * b, 8);
    constexpr std::uint64_t kLow7 = 0x7f7f7f7f7f7f7f7fULL;
    const std::uint64_t high = ((((w & kLow7) + kLow7) | w) & ~kLow7) >> 7;
    bits |= static_cast<std::uint32_t>((high * 0x0102040810204080ULL) >> 56) << (8 * b);
  }
  return bits;
}

// Bits 0, 4, 8, ... 28 of x as 8 contiguous bits.
std::uint32_t every_fourth_portable(std::uint32_t x) {
  std::uint32_t r = 0;
  for (int i = 0; i < 8; ++i) r |= ((x >> (4 * i)) & 1U) << i;
  return r;
}

// The tail of a row (the last, partial pixel column): its 4 pixel words and
// the any / full bits of its 8 tiles. Pixels past the right edge count as
// non-zero for "full": rectangle tests never reach them.
void tail_column(const std::uint8_t* const* in, int c, int tail, std::uint32_t* p,
                 std::uint32_t& any8, std::uint32_t& full8) {
  for (int r = 0; r < kTile; ++r) p[r] = pixel_bits_portable(in[r] + 32 * c, tail);
  const std::uint32_t beyond = ~((std::uint32_t{1} << tail) - 1);
  // Bit 4i of a4 (f4): any (all) of bits 4i .. 4i + 3.
  std::uint32_t a4 = p[0] | p[1] | p[2] | p[3];
  a4 |= a4 >> 2;
  a4 |= a4 >> 1;
  std::uint32_t f4 = (p[0] & p[1] & p[2] & p[3]) | beyond;
  f4 &= f4 >> 2;
  f4 &= f4 >> 1;
  any8 = every_fourth_portable(a4);
  full8 = every_fourth_portable(f4);
}

// A whole pixel column (32 pixels) of a tile row, portably.
void column_portable(const std::uint8_t* const* in, int c, std::uint32_t* p, std::uint32_t& any8,
                     std::uint32_t& full8) {
  for (int r = 0; r < kTile; ++r) p[r] = pixel_bits_portable(in[r] + 32 * c, 32);
  std::uint32_t a4 = p[0] | p[1] | p[2] | p[3];
  a4 |= a4 >> 2;
  a4 |= a4 >> 1;
  std::uint32_t f4 = p[0] & p[1] & p[2] & p[3];
  f4 &= f4 >> 2;
  f4 &= f4 >> 1;
  any8 = every_fourth_portable(a4);
  full8 = every_fourth_portable(f4);
}

// One pass over the mask, four rows (one tile row) at a time: the pixel
// words of each row, and the tile row's "any" and "full" bits. `column`
// does a whole 32-pixel column of the four rows.
template <typename ColumnFn>
[[gnu::always_inline]] inline void build_rows(const cv::Mat& mask, MaskTileView& v,
                                              std::uint64_t* any, std::uint64_t* full,
                                              std::uint32_t* pixels, ColumnFn&& column) {
  const int w = v.width, h = v.height;
  const int whole = w / 32;         // 32-pixel columns wholly inside the row
  const int tail = w - 32 * whole;  // pixels of the last, partial column
  const auto ps = static_cast<std::size_t>(v.pixel_stride);
  const auto tw = static_cast<std::size_t>(v.tile_words);
  const int tiles_y = (h + kTile - 1) / kTile;
  for (int ty = 0; ty < tiles_y; ++ty) {
    // Rows past the bottom repeat the last row: the same word ORed or ANDed
    // twice changes nothing (and is stored to the same place).
    const std::uint8_t* in[kTile];
    std::size_t out[kTile];  // row offsets into each pixel column
    for (int r = 0; r < kTile; ++r) {
      const int y = std::min(h - 1, ty * kTile + r);
      in[r] = mask.ptr<std::uint8_t>(y);
      out[r] = static_cast<std::size_t>(y);
    }
    std::uint64_t* a_row = any + static_cast<std::size_t>(ty) * tw;
    std::uint64_t* f_row = full + static_cast<std::size_t>(ty) * tw;
    // A tile word holds the tiles of 8 pixel columns: gathered in registers,
    // stored once (every tile word of the row is stored, none read).
    std::uint64_t a_word = 0, f_word = 0;
    const auto add = [&](int c, const std::uint32_t* p, std::uint32_t any8, std::uint32_t full8) {
      std::uint32_t* col = pixels + static_cast<std::size_t>(c) * ps;
      for (int r = 0; r < kTile; ++r) col[out[r]] = p[r];
      const int t = 8 * (c & 7);  // first tile of this column in its tile word
      a_word |= static_cast<std::uint64_t>(any8) << t;
      f_word |= static_cast<std::uint64_t>(full8) << t;
      if ((c & 7) == 7 || c == v.pixel_words - 1) {
        a_row[c >> 3] = a_word;
        f_row[c >> 3] = f_word;
        a_word = 0;
        f_word = 0;
      }
    };
    for (int c = 0; c < whole; ++c) {
      std::uint32_t p[kTile], any8 = 0, full8 = 0;
      column(in, c, p, any8, full8);
      add(c, p, any8, full8);
    }
    if (tail != 0) {
      std::uint32_t p[kTile], any8 = 0, full8 = 0;
      tail_column(in, whole, tail, p, any8, full8);
      add(whole, p, any8, full8);
    }
  }
}

void build_portable(const cv::Mat& mask, MaskTileView& v, std::uint64_t* any, std::uint64_t* full,
                    std::uint32_t* pixels) {
  build_rows(mask, v, any, full, pixels, column_portable);
}

#if defined(__x86_64__) && defined(__GNUC__)
// A whole column with AVX2: each row's bits by compare + movemask; a tile
// (4 pixels x 4 rows) is one 32-bit lane of the rows' OR (any) and minimum
// (full) bytes.
[[gnu::target("avx2")]] inline void column_avx2(const std::uint8_t* const* in, int c,
                                                std::uint32_t* p, std::uint32_t& any8,
                                                std::uint32_t& full8) {
  const __m256i zero = _mm256_setzero_si256();
  __m256i row[kTile];
  for (int r = 0; r < kTile; ++r) {
    row[r] = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(in[r] + 32 * c));
    p[r] = ~static_cast<std::uint32_t>(_mm256_movemask_epi8(_mm256_cmpeq_epi8(row[r], zero)));
  }
  const __m256i o =
      _mm256_or_si256(_mm256_or_si256(row[0], row[1]), _mm256_or_si256(row[2], row[3]));
  const __m256i m =
      _mm256_min_epu8(_mm256_min_epu8(row[0], row[1]), _mm256_min_epu8(row[2], row[3]));
  any8 = ~static_cast<std::uint32_t>(
             _mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpeq_epi32(o, zero)))) &
         0xFFU;
  // Lanes without a zero byte: every pixel of the tile non-zero.
  full8 = static_cast<std::uint32_t>(_mm256_movemask_ps(
      _mm256_castsi256_ps(_mm256_cmpeq_epi32(_mm256_cmpeq_epi8(m, zero), zero))));
}

[[gnu::target("avx2")]] void build_avx2(const cv::Mat& mask, MaskTileView& v, std::uint64_t* any,
                                        std::uint64_t* full, std::uint32_t* pixels) {
  build_rows(mask, v, any, full, pixels, column_avx2);
}
#endif

}  // namespace

void MaskTiles::build(const cv::Mat& mask, bool portable) {
  MaskTileView& v = view_;
  v.width = mask.cols;
  v.height = mask.rows;
  const int tiles_x = (v.width + kTile - 1) / kTile;
  const int tiles_y = (v.height + kTile - 1) / kTile;
  v.tile_words = (tiles_x + 63) / 64;
  v.pixel_words = (v.width + 31) / 32;
  v.pixel_stride = v.height;
  // A pixel word's eight tiles never straddle two tile words (8 divides 64).
  const auto tile_size = static_cast<std::size_t>(v.tile_words) * static_cast<std::size_t>(tiles_y);
  any_.resize(tile_size);
  full_.resize(tile_size);
  // A spare zero column after the last (the kernels read columns in pairs),
  // then 8 words (they read 8 rows at a time).
  const std::size_t used =
      static_cast<std::size_t>(v.pixel_words) * static_cast<std::size_t>(v.pixel_stride);
  pixels_.resize(used + static_cast<std::size_t>(v.pixel_stride) + 8);
  std::fill(pixels_.begin() + static_cast<std::ptrdiff_t>(used), pixels_.end(), 0U);
  v.any = any_.data();
  v.full = full_.data();
  v.pixels = pixels_.data();
#if defined(__x86_64__) && defined(__GNUC__)
  static const bool have_avx2 = __builtin_cpu_supports("avx2");
  if (have_avx2 && !portable) {
    build_avx2(mask, v, any_.data(), full_.data(), pixels_.data());
    return;
  }
#endif
  build_portable(mask, v, any_.data(), full_.data(), pixels_.data());
}

std::pair<bool, bool> MaskTiles::exact(int x0, int y0, int x1, int y1, bool portable) const {
  bool none = false, all = false;
#if defined(HULLCAP_CARVE_HAVE_AVX2)
  static const bool have_avx2 = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  if (have_avx2 && !portable) {
    carve_kernel::avx2::pixels_exact(view_, x0, y0, x1, y1, none, all);
    return {none, all};
  }
#endif
  carve_kernel::portable::pixels_exact(view_, x0, y0, x1, y1, none, all);
  return {none, all};
}

bool MaskTiles::none(int x0, int y0, int x1, int y1) const {
  return carve_kernel::portable::tiles_none(view_, x0, y0, x1, y1);
}

bool MaskTiles::all(int x0, int y0, int x1, int y1) const {
  return carve_kernel::portable::tiles_all(view_, x0, y0, x1, y1);
}

}  // namespace hullcap
