#include "actors/carving/mask_tiles.hpp"

#include <algorithm>
#include <cstring>
#include <type_traits>

namespace hullcap {

namespace {

// A tile row's pixels as one word: 4 or 8 bytes.
using TileWord = MaskTiles::Word;
static_assert(MaskTiles::kTileShift == 2 || MaskTiles::kTileShift == 3);
constexpr TileWord kLow7 = static_cast<TileWord>(0x7f7f7f7f7f7f7f7fULL);
constexpr TileWord kHigh = static_cast<TileWord>(0x8080808080808080ULL);

// High bit of each byte set iff that byte is non-zero (no carries across bytes).
inline TileWord nonzero_bytes(TileWord w) { return (((w & kLow7) + kLow7) | w) & kHigh; }

}  // namespace

void MaskTiles::build(const cv::Mat& mask) {
  constexpr int kTile = 1 << kTileShift;
  width_ = mask.cols;
  height_ = mask.rows;
  tiles_x_ = (width_ + kTile - 1) / kTile;
  tiles_y_ = (height_ + kTile - 1) / kTile;
  stride_ = tiles_x_ + 1;
  const auto sat_size = static_cast<std::size_t>(stride_) * static_cast<std::size_t>(tiles_y_ + 1);
  any_.assign(sat_size, 0);
  full_.assign(sat_size, 0);
  row_any_.resize(static_cast<std::size_t>(tiles_x_));
  row_all_.resize(static_cast<std::size_t>(tiles_x_));
  const int whole = width_ / kTile;  // tiles with all 8 columns inside the image
  for (int ty = 0; ty < tiles_y_; ++ty) {
    std::fill(row_any_.begin(), row_any_.end(), 0);
    std::fill(row_all_.begin(), row_all_.end(), kHigh);
    const int y_end = std::min(height_, (ty + 1) * kTile);
    for (int y = ty * kTile; y < y_end; ++y) {
      const std::uint8_t* row = mask.ptr<std::uint8_t>(y);
      for (int tx = 0; tx < whole; ++tx) {
        TileWord w;
        std::memcpy(&w, row + tx * kTile, sizeof(w));
        const std::uint64_t nz = nonzero_bytes(w);
        row_any_[static_cast<std::size_t>(tx)] |= nz;
        row_all_[static_cast<std::size_t>(tx)] &= nz;
      }
      if (whole < tiles_x_) {
        // Partial last tile: missing columns are zero for "any", non-zero for "all".
        TileWord w_any = 0;
        TileWord w_all = static_cast<TileWord>(~TileWord{0});
        std::memcpy(&w_any, row + whole * kTile, static_cast<std::size_t>(width_ - whole * kTile));
        std::memcpy(&w_all, row + whole * kTile, static_cast<std::size_t>(width_ - whole * kTile));
        row_any_[static_cast<std::size_t>(whole)] |= nonzero_bytes(w_any);
        row_all_[static_cast<std::size_t>(whole)] &= nonzero_bytes(w_all);
      }
    }
    // Summed-area tables, one tile row at a time.
    std::uint16_t run_any = 0;
    std::uint16_t run_full = 0;
    const std::size_t above = static_cast<std::size_t>(ty) * static_cast<std::size_t>(stride_);
    const std::size_t here = above + static_cast<std::size_t>(stride_);
    for (int tx = 0; tx < tiles_x_; ++tx) {
      // 16-bit arithmetic that wraps around, on purpose (see MaskTiles::sum).
      run_any = static_cast<std::uint16_t>(run_any + (row_any_[static_cast<std::size_t>(tx)] != 0));
      run_full =
          static_cast<std::uint16_t>(run_full + (row_all_[static_cast<std::size_t>(tx)] == kHigh));
      any_[here + static_cast<std::size_t>(tx) + 1] =
          static_cast<std::uint16_t>(any_[above + static_cast<std::size_t>(tx) + 1] + run_any);
      full_[here + static_cast<std::size_t>(tx) + 1] =
          static_cast<std::uint16_t>(full_[above + static_cast<std::size_t>(tx) + 1] + run_full);
    }
  }
}

}  // namespace hullcap
