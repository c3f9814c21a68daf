// Skin colour look-up table: a trained per-colour-cell skin probability
// (file format below), and the thresholded byte table applied per pixel.
#pragma once

#include "actors/segmentation/cleanup.hpp"

#include <opencv2/core.hpp>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace hullcap {

// The colour cells a table is indexed by. Only kRgb is applied at run time;
// kNormRg (r = R/(R+G+B), g = G/(R+G+B)) is kept for the trainer's comparison.
enum class SkinSpace { kRgb, kNormRg };

// P(skin | colour cell) quantised to 0..255, equal class priors.
// File: text header lines "hullcap-skin-table 1", "space rgb|normrg",
// "bins N", "threshold T", any "note ..." lines, "end", then the cells as
// raw bytes (N^3 for rgb, index (r * N + g) * N + b; N^2 for normrg).
struct SkinTable {
  SkinSpace space = SkinSpace::kRgb;
  int bins = 64;                   // cells per axis, a power of two from 8 to 256 for rgb
  double threshold = 0.5;          // probability: trained operating point
  std::vector<std::string> notes;  // provenance (data set, split, smoothing)
  std::vector<std::uint8_t> cells;

  [[nodiscard]] std::size_t index(std::uint8_t b, std::uint8_t g, std::uint8_t r) const;
  [[nodiscard]] double probability(std::uint8_t b, std::uint8_t g, std::uint8_t r) const {
    return cells[index(b, g, r)] / 255.0;
  }
  // Throws hullcap::Error naming the file and what is wrong.
  static SkinTable load(const std::filesystem::path& path);
  void save(const std::filesystem::path& path) const;
};

// The shipped table: found beside the build tree (HULLCAP_DATA_DIR), then
// relative to the executable (<exe dir>/../data, <exe dir>/../share/hullcap),
// then /usr/share/hullcap. Throws hullcap::Error listing where it looked.
std::filesystem::path default_skin_table_path();

// The run-time classifier: one byte per RGB cell (0 | 255), small enough to
// stay in L2. Immutable; safe to share between threads.
class SkinClassifier {
 public:
  SkinClassifier() = default;
  // threshold < 0 uses the table's own. Throws hullcap::Error for a table
  // whose space is not rgb or whose threshold is outside [0, 1].
  explicit SkinClassifier(const SkinTable& table, double threshold = -1.0);

  [[nodiscard]] bool is_skin(std::uint8_t b, std::uint8_t g, std::uint8_t r) const {
    return lut_[cell(b, g, r)] != 0;
  }
  // skin = 255 where bgr is skin inside the spans and `inside` is non-zero,
  // 0 elsewhere (the whole image is written; skin is not reallocated).
  // Returns the skin pixel count.
  int classify(const cv::Mat& bgr, const std::vector<RowSpan>& spans, const cv::Mat& inside,
               cv::Mat& skin) const;
  [[nodiscard]] double threshold() const { return threshold_; }
  [[nodiscard]] bool empty() const { return lut_.empty(); }

 private:
  [[nodiscard]] std::size_t cell(std::uint8_t b, std::uint8_t g, std::uint8_t r) const {
    return (((static_cast<std::size_t>(r) >> shift_) << (2 * bits_)) |
            ((static_cast<std::size_t>(g) >> shift_) << bits_) |
            (static_cast<std::size_t>(b) >> shift_));
  }
  std::vector<std::uint8_t> lut_;
  int bits_ = 0;
  int shift_ = 0;
  double threshold_ = 0.5;
};

}  // namespace hullcap
