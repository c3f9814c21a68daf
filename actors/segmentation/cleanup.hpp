// Silhouette clean-up after the background test: morphology, then connected
// components (keep the largest and those above an area fraction of it), then
// hole filling. The fast path labels runs of a row instead of pixels.
#pragma once

#include <opencv2/core.hpp>

#include <cstdint>
#include <vector>

namespace hullcap {

struct CleanupOptions {
  int morphology_radius = 1;  // px: open then close with a (2r+1)x(2r+1) square; 0 = none
  double min_component_fraction = 0.05;  // of the largest component's area, in [0, 1]
  bool fill_holes = true;                // fill background regions enclosed by the kept components
  // Throws hullcap::Error naming the bad field.
  void check() const;
};

struct CleanupStats {
  int components = 0;  // 8-connected foreground components after morphology
  int kept = 0;        // components kept
  int pixels = 0;      // foreground pixels of the result (holes included)
};

// One horizontal span [x0, x1) of the result on row y.
struct RowSpan {
  int y = 0;
  int x0 = 0;
  int x1 = 0;
};

// Run-based labelling: a silhouette has a few runs per row, so union-find over
// runs touches ~1000 items instead of 300,000 pixels. Buffers grow to the
// largest frame seen and are reused: no allocation per frame in steady state.
// Threading: one instance per thread (it owns scratch buffers).
class RunCleaner {
 public:
  explicit RunCleaner(const CleanupOptions& options = {});

  // mask: CV_8UC1, non-zero = foreground; it is used as scratch for the
  // morphology. out: CV_8UC1 of the same size, written 0 | 255 (not reallocated).
  // spans() afterwards lists the result's foreground spans in row order.
  CleanupStats run(cv::Mat& mask, cv::Mat& out);
  [[nodiscard]] const std::vector<RowSpan>& spans() const { return spans_; }
  [[nodiscard]] const CleanupOptions& options() const { return options_; }

 private:
  struct Run {
    int x0;
    int x1;  // exclusive
  };
  void morphology(cv::Mat& mask);
  int find(int i);
  void unite(int a, int b);

  CleanupOptions options_;
  cv::Mat scratch_;
  cv::Mat kernel_;
  std::vector<Run> runs_;
  std::vector<int> row_begin_;  // first run of each row; size rows + 1
  std::vector<int> parent_;
  std::vector<int> area_;
  std::vector<std::uint8_t> keep_;
  std::vector<Run> gaps_;
  std::vector<int> gap_row_begin_;
  std::vector<std::uint8_t> border_;
  std::vector<RowSpan> spans_;
  std::vector<Run> kept_row_;
};

// The reference: cv::morphologyEx, cv::connectedComponentsWithStats on the
// mask (8-connected) and on its inverse (4-connected: regions not touching the
// image border are holes). Same result as RunCleaner; allocates per call.
CleanupStats cleanup_reference(const cv::Mat& mask, const CleanupOptions& options, cv::Mat& out);

}  // namespace hullcap
