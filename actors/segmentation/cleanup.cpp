#include "actors/segmentation/cleanup.hpp"

#include "runtime/core/error.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>

namespace hullcap {

void CleanupOptions::check() const {
  if (morphology_radius < 0 || morphology_radius > 15)
    throw Error(
        fmt::format("segmentation options: morphology_radius must be in [0, 15] px (got {})",
                    morphology_radius));
  if (!(min_component_fraction >= 0 && min_component_fraction <= 1))
    throw Error(
        fmt::format("segmentation options: min_component_fraction must be in [0, 1] (got {})",
                    min_component_fraction));
}

namespace {

cv::Mat square_kernel(int radius) {
  return cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * radius + 1, 2 * radius + 1));
}

std::uint64_t load64(const std::uint8_t* p) {
  std::uint64_t v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

}  // namespace

RunCleaner::RunCleaner(const CleanupOptions& options) : options_(options) {
  options_.check();
  if (options_.morphology_radius > 0) kernel_ = square_kernel(options_.morphology_radius);
}

void RunCleaner::morphology(cv::Mat& mask) {
  if (options_.morphology_radius == 0) return;
  scratch_.create(mask.size(), CV_8UC1);
  // Open (drop specks), then close (bridge one-pixel cracks); ping-pong
  // between the mask and one scratch image so nothing is allocated per frame.
  cv::erode(mask, scratch_, kernel_);
  cv::dilate(scratch_, mask, kernel_);
  cv::dilate(mask, scratch_, kernel_);
  cv::erode(scratch_, mask, kernel_);
}

int RunCleaner::find(int i) {
  while (parent_[i] != i) {
    parent_[i] = parent_[parent_[i]];
    i = parent_[i];
  }
  return i;
}

void RunCleaner::unite(int a, int b) {
  a = find(a);
  b = find(b);
  if (a == b) return;
  if (a < b)
    parent_[b] = a;
  else
    parent_[a] = b;
}

CleanupStats RunCleaner::run(cv::Mat& mask, cv::Mat& out) {
  HULLCAP_CHECK(mask.type() == CV_8UC1 && out.type() == CV_8UC1 && mask.size() == out.size(),
                "RunCleaner::run: mask and out must be CV_8UC1 of one size");
  morphology(mask);
  const int w = mask.cols;
  const int h = mask.rows;

  // 1. Foreground runs, row by row (skipping eight bytes at a time).
  runs_.clear();
  row_begin_.resize(static_cast<std::size_t>(h) + 1);
  for (int y = 0; y < h; ++y) {
    row_begin_[y] = static_cast<int>(runs_.size());
    const std::uint8_t* p = mask.ptr<std::uint8_t>(y);
    int x = 0;
    while (x < w) {
      while (x + 8 <= w && load64(p + x) == 0) x += 8;
      while (x < w && p[x] == 0) ++x;
      if (x >= w) break;
      const int x0 = x;
      while (x + 8 <= w && load64(p + x) == ~std::uint64_t{0}) x += 8;
      while (x < w && p[x] != 0) ++x;
      runs_.push_back({x0, x});
    }
  }
  row_begin_[h] = static_cast<int>(runs_.size());

  // 2. Union-find over runs, 8-connected: runs on adjacent rows touch when
  // they overlap or meet diagonally.
  const int n = static_cast<int>(runs_.size());
  parent_.resize(n);
  for (int i = 0; i < n; ++i) parent_[i] = i;
  for (int y = 1; y < h; ++y) {
    int i = row_begin_[y - 1];
    int j = row_begin_[y];
    const int ie = row_begin_[y];
    const int je = row_begin_[y + 1];
    while (i < ie && j < je) {
      const Run& a = runs_[i];
      const Run& b = runs_[j];
      if (a.x0 <= b.x1 && b.x0 <= a.x1) unite(i, j);
      if (a.x1 < b.x1)
        ++i;
      else
        ++j;
    }
  }

  // 3. Component areas; keep the largest and those above the fraction.
  area_.assign(n, 0);
  CleanupStats stats;
  int largest = 0;
  for (int i = 0; i < n; ++i) {
    const int r = find(i);
    if (r == i) ++stats.components;
    area_[r] += runs_[i].x1 - runs_[i].x0;
  }
  for (int i = 0; i < n; ++i) largest = std::max(largest, area_[i]);
  keep_.assign(n, 0);
  const double min_area = options_.min_component_fraction * largest;
  for (int i = 0; i < n; ++i)
    if (parent_[i] == i && area_[i] > 0 && area_[i] >= min_area) {
      keep_[i] = 1;
      ++stats.kept;
    }

  // 4. Kept runs per row (in place) and the background gaps between them.
  int kept = 0;
  for (int y = 0; y < h; ++y) {
    const int b = row_begin_[y];
    const int e = row_begin_[y + 1];
    row_begin_[y] = kept;
    for (int i = b; i < e; ++i)
      if (keep_[find(i)] != 0) runs_[kept++] = runs_[i];
  }
  row_begin_[h] = kept;

  gaps_.clear();
  gap_row_begin_.resize(static_cast<std::size_t>(h) + 1);
  if (options_.fill_holes) {
    for (int y = 0; y < h; ++y) {
      gap_row_begin_[y] = static_cast<int>(gaps_.size());
      int x = 0;
      for (int i = row_begin_[y]; i < row_begin_[y + 1]; ++i) {
        if (runs_[i].x0 > x) gaps_.push_back({x, runs_[i].x0});
        x = runs_[i].x1;
      }
      if (x < w) gaps_.push_back({x, w});
    }
    gap_row_begin_[h] = static_cast<int>(gaps_.size());
    // Background is 4-connected (the dual of 8-connected foreground): gaps
    // on adjacent rows join only when they share a column.
    const int g = static_cast<int>(gaps_.size());
    parent_.resize(g);
    for (int i = 0; i < g; ++i) parent_[i] = i;
    for (int y = 1; y < h; ++y) {
      int i = gap_row_begin_[y - 1];
      int j = gap_row_begin_[y];
      const int ie = gap_row_begin_[y];
      const int je = gap_row_begin_[y + 1];
      while (i < ie && j < je) {
        const Run& a = gaps_[i];
        const Run& b = gaps_[j];
        if (a.x0 < b.x1 && b.x0 < a.x1) unite(i, j);
        if (a.x1 < b.x1)
          ++i;
        else
          ++j;
      }
    }
    border_.assign(g, 0);
    for (int y = 0; y < h; ++y)
      for (int i = gap_row_begin_[y]; i < gap_row_begin_[y + 1]; ++i)
        if (y == 0 || y == h - 1 || gaps_[i].x0 == 0 || gaps_[i].x1 == w) border_[find(i)] = 1;
  }

  // 5. Write the result and its spans; an inner gap that is a hole joins the
  // runs on both sides into one span.
  spans_.clear();
  for (int y = 0; y < h; ++y) {
    std::uint8_t* o = out.ptr<std::uint8_t>(y);
    std::memset(o, 0, static_cast<std::size_t>(w));
    const int b = row_begin_[y];
    const int e = row_begin_[y + 1];
    if (b == e) continue;
    // Index of the gap right after run i (the leading gap exists when the
    // first run does not start at x = 0).
    const int lead = runs_[b].x0 > 0 ? 1 : 0;
    RowSpan span{y, runs_[b].x0, runs_[b].x1};
    for (int i = b + 1; i < e; ++i) {
      bool hole = false;
      if (options_.fill_holes) {
        const int gi = gap_row_begin_[y] + lead + (i - 1 - b);
        hole = border_[find(gi)] == 0;
      }
      if (hole) {
        span.x1 = runs_[i].x1;
      } else {
        spans_.push_back(span);
        span = {y, runs_[i].x0, runs_[i].x1};
      }
    }
    spans_.push_back(span);
  }
  for (const RowSpan& s : spans_) {
    std::memset(out.ptr<std::uint8_t>(s.y) + s.x0, 255, static_cast<std::size_t>(s.x1 - s.x0));
    stats.pixels += s.x1 - s.x0;
  }
  return stats;
}

CleanupStats cleanup_reference(const cv::Mat& mask, const CleanupOptions& options, cv::Mat& out) {
  options.check();
  cv::Mat m = mask != 0;
  if (options.morphology_radius > 0) {
    const cv::Mat k = square_kernel(options.morphology_radius);
    cv::morphologyEx(m, m, cv::MORPH_OPEN, k);
    cv::morphologyEx(m, m, cv::MORPH_CLOSE, k);
  }
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(m, labels, stats, centroids, 8, CV_32S);
  CleanupStats result;
  result.components = n - 1;
  int largest = 0;
  for (int l = 1; l < n; ++l) largest = std::max(largest, stats.at<int>(l, cv::CC_STAT_AREA));
  std::vector<std::uint8_t> keep(static_cast<std::size_t>(n), 0);
  for (int l = 1; l < n; ++l)
    if (stats.at<int>(l, cv::CC_STAT_AREA) >= options.min_component_fraction * largest) {
      keep[l] = 255;
      ++result.kept;
    }
  out.create(mask.size(), CV_8UC1);
  for (int y = 0; y < m.rows; ++y)
    for (int x = 0; x < m.cols; ++x) out.at<std::uint8_t>(y, x) = keep[labels.at<int>(y, x)];
  if (options.fill_holes) {
    cv::Mat inv = out == 0;
    const int nb = cv::connectedComponentsWithStats(inv, labels, stats, centroids, 4, CV_32S);
    std::vector<std::uint8_t> hole(static_cast<std::size_t>(nb), 0);
    for (int l = 1; l < nb; ++l) {
      const int x = stats.at<int>(l, cv::CC_STAT_LEFT);
      const int y = stats.at<int>(l, cv::CC_STAT_TOP);
      const int bw = stats.at<int>(l, cv::CC_STAT_WIDTH);
      const int bh = stats.at<int>(l, cv::CC_STAT_HEIGHT);
      hole[l] = x > 0 && y > 0 && x + bw < m.cols && y + bh < m.rows;
    }
    for (int y = 0; y < m.rows; ++y)
      for (int x = 0; x < m.cols; ++x)
        if (hole[labels.at<int>(y, x)] != 0) out.at<std::uint8_t>(y, x) = 255;
  }
  result.pixels = cv::countNonZero(out);
  return result;
}

}  // namespace hullcap
