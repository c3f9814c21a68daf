// Per-frame summary of a silhouette mask for the fast carver: one bit per
// pixel (non-zero or not), in columns of 32 pixels stored row after row (so
// a rectangle's rows are consecutive words), and per 4x4-pixel tile an "any
// pixel non-zero" bit and an "every pixel non-zero" bit, packed in rows of
// 64-bit words. Built in one pass over the mask (AVX2 where the CPU has it);
// a rectangle test scans the tile rows it covers and only ever errs towards
// "mixed".
#pragma once

#include <opencv2/core.hpp>

#include <cstdint>
#include <utility>
#include <vector>

namespace hullcap {

// The built summary as plain pointers, for the carving kernels.
struct MaskTileView {
  const std::uint64_t* any =
      nullptr;  // tiles_y rows of tile_words: bit = tile has a non-zero pixel
  const std::uint64_t* full = nullptr;  // same layout: bit = every pixel of the tile is non-zero
  // Pixel bits: word (column c, row y) = pixels[c * pixel_stride + y], bit
  // i = pixel (32 c + i, y) non-zero. A spare zero column follows the last,
  // then 8 spare words.
  const std::uint32_t* pixels = nullptr;
  int tile_words = 0;    // 64-bit words per tile row
  int pixel_words = 0;   // 32-pixel columns
  int pixel_stride = 0;  // 32-bit words from one column to the next (>= height)
  int width = 0;         // pixels
  int height = 0;        // pixels
};

class MaskTiles {
 public:
  static constexpr int kTileShift = 2;  // log2 of the tile side (pixels)
  // The kernels test rectangles up to this size (pixels) pixel by pixel.
  static constexpr int kExactWidth = 32;
  static constexpr int kExactHeight = 64;

  // Rebuilds the summary from a CV_8UC1 mask; reuses its storage. portable:
  // use the scalar path even where AVX2 is available (tests compare them).
  void build(const cv::Mat& mask, bool portable = false);
  [[nodiscard]] int width() const { return view_.width; }
  [[nodiscard]] int height() const { return view_.height; }
  [[nodiscard]] const MaskTileView& view() const { return view_; }
  // Rectangle [x0, x1] x [y0, y1] in pixels, inclusive, inside the image.
  // none(): true only if every pixel of it is zero.
  [[nodiscard]] bool none(int x0, int y0, int x1, int y1) const;
  // all(): true only if every pixel of it is non-zero.
  [[nodiscard]] bool all(int x0, int y0, int x1, int y1) const;
  // The kernels' pixel-exact test of a rectangle at most kExactWidth x
  // kExactHeight pixels inside the image: {every pixel zero, every pixel
  // non-zero} (tests). portable: the portable kernel's, else the AVX2 one
  // where available.
  [[nodiscard]] std::pair<bool, bool> exact(int x0, int y0, int x1, int y1,
                                            bool portable = false) const;
  // The pixel bit (tests).
  [[nodiscard]] bool pixel(int x, int y) const {
    return ((view_.pixels[static_cast<std::size_t>(x >> 5) *
                              static_cast<std::size_t>(view_.pixel_stride) +
                          static_cast<std::size_t>(y)] >>
             (x & 31)) &
            1U) != 0;
  }

 private:
  MaskTileView view_;
  std::vector<std::uint64_t> any_;
  std::vector<std::uint64_t> full_;
  std::vector<std::uint32_t> pixels_;
};

}  // namespace hullcap
