// Per-frame summary of a silhouette mask for conservative rectangle tests:
// the mask is cut into 4x4-pixel tiles and two summed-area tables count the
// tiles that hold a non-zero pixel and the tiles that are wholly non-zero.
// A rectangle test answers in O(1) and only ever errs towards "mixed".
#pragma once

#include <opencv2/core.hpp>

#include <cstdint>
#include <type_traits>
#include <vector>

namespace hullcap {

class MaskTiles {
 public:
  static constexpr int kTileShift = 2;  // log2 of the tile side (pixels): 4 or 8
  // A tile row's pixels as one machine word.
  using Word = std::conditional_t<kTileShift == 2, std::uint32_t, std::uint64_t>;

  // Rebuilds the tables from a CV_8UC1 mask; reuses its storage.
  void build(const cv::Mat& mask);
  [[nodiscard]] int width() const { return width_; }
  [[nodiscard]] int height() const { return height_; }
  // Rectangle [x0, x1] x [y0, y1] in pixels, inclusive, inside the image.
  // none(): true only if every pixel of it is zero.
  [[nodiscard]] bool none(int x0, int y0, int x1, int y1) const {
    const int tiles = tile_count(x0, y0, x1, y1);
    return tiles < kMaxExactTiles && sum(any_, x0, y0, x1, y1) == 0;
  }
  // all(): true only if every pixel of it is non-zero.
  [[nodiscard]] bool all(int x0, int y0, int x1, int y1) const {
    const int tiles = tile_count(x0, y0, x1, y1);
    return tiles < kMaxExactTiles && sum(full_, x0, y0, x1, y1) == tiles;
  }

 private:
  // The tables hold 16-bit counts that wrap around (half the cache of 32-bit
  // ones): a rectangle's sum is exact modulo 2^16, so rectangles of 2^16 tiles
  // or more are never decided (answered "mixed", which is always safe).
  static constexpr int kMaxExactTiles = 1 << 16;

  [[nodiscard]] static int tile_count(int x0, int y0, int x1, int y1) {
    return ((x1 >> kTileShift) - (x0 >> kTileShift) + 1) *
           ((y1 >> kTileShift) - (y0 >> kTileShift) + 1);
  }
  [[nodiscard]] int sum(const std::vector<std::uint16_t>& sat, int x0, int y0, int x1,
                        int y1) const {
    const int tx0 = x0 >> kTileShift, tx1 = (x1 >> kTileShift) + 1;
    const int ty0 = y0 >> kTileShift, ty1 = (y1 >> kTileShift) + 1;
    const auto at = [&](int tx, int ty) {
      return sat[static_cast<std::size_t>(ty) * static_cast<std::size_t>(stride_) +
                 static_cast<std::size_t>(tx)];
    };
    return static_cast<std::uint16_t>(at(tx1, ty1) - at(tx0, ty1) - at(tx1, ty0) + at(tx0, ty0));
  }

  int width_ = 0;
  int height_ = 0;
  int tiles_x_ = 0;
  int tiles_y_ = 0;
  int stride_ = 0;                   // tiles_x_ + 1
  std::vector<std::uint16_t> any_;   // SAT of "tile has a non-zero pixel", (tiles_y_+1) x stride_
  std::vector<std::uint16_t> full_;  // SAT of "tile is wholly non-zero" (pixels past the image
                                     // edge count as non-zero: rectangles never reach them)
  std::vector<Word> row_any_;        // per tile of the current tile row: OR of its pixel words
  std::vector<Word> row_all_;        // per tile: AND of its pixel words
};

}  // namespace hullcap
