// Training and measuring skin tables from labelled pixels: the UCI skin set
// (B, G, R, label per line), a deterministic split by distinct colour, ratio
// tables with optional smoothing, and TPR / FPR at an operating point.
#pragma once

#include "actors/segmentation/skin_lut.hpp"

#include <cstdint>
#include <filesystem>
#include <vector>

namespace hullcap {

// One distinct colour with how many labelled pixels had it.
struct SkinSample {
  std::uint8_t b = 0;
  std::uint8_t g = 0;
  std::uint8_t r = 0;
  std::uint32_t skin = 0;      // pixels labelled skin
  std::uint32_t non_skin = 0;  // pixels labelled non-skin
};

// Reads "B<TAB>G<TAB>R<TAB>label" lines (label 1 = skin, 2 = non-skin; LF or
// CRLF) and merges equal colours. Throws hullcap::Error naming file:line.
std::vector<SkinSample> read_uci_skin(const std::filesystem::path& path);

// Adds labelled pixels (e.g. a studio frame and its true skin mask inside its
// true silhouette) to a colour histogram of samples.
void add_labelled_pixels(const cv::Mat& bgr, const cv::Mat& skin_mask, const cv::Mat& region,
                         std::vector<SkinSample>& samples);

// The split: a colour is in the held-out half when a fixed 64-bit hash of it
// is odd, so no colour is in both halves and the split never changes.
bool is_held_out(std::uint8_t b, std::uint8_t g, std::uint8_t r);
void split_by_colour(const std::vector<SkinSample>& all, std::vector<SkinSample>& train,
                     std::vector<SkinSample>& held_out);

struct SkinTrainOptions {
  SkinSpace space = SkinSpace::kRgb;
  int bins = 32;          // cells per axis
  double smoothing = 0;   // cells: sigma of a Gaussian blur of both histograms; 0 = none
  double max_fpr = 0.01;  // fraction: the threshold is the lowest whose training FPR stays below
  void check() const;
};

// Ratio table P = (S / Ns) / (S / Ns + N / Nn) per cell (equal priors), with
// the threshold set on the training samples to the lowest with FPR <= max_fpr.
SkinTable train_skin_table(const std::vector<SkinSample>& train, const SkinTrainOptions& options);

struct SkinRates {
  double threshold = 0;
  double tpr = 0;  // skin pixels classified skin / skin pixels
  double fpr = 0;  // non-skin pixels classified skin / non-skin pixels
};
// Rates of `table` at `threshold` (probability) over the samples' pixels.
SkinRates skin_rates(const SkinTable& table, const std::vector<SkinSample>& samples,
                     double threshold);
// The best TPR over the table's 256 levels with FPR <= max_fpr (an ROC read-out).
SkinRates best_rates_at_fpr(const SkinTable& table, const std::vector<SkinSample>& samples,
                            double max_fpr);

}  // namespace hullcap
