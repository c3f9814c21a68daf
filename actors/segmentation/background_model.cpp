#include "actors/segmentation/background_model.hpp"

#include "runtime/core/error.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>

namespace hullcap {

void BackgroundOptions::check() const {
  auto positive = [](double v, const char* field) {
    if (!(v > 0) || !std::isfinite(v))
      throw Error(fmt::format("segmentation options: {} must be > 0 (got {})", field, v));
  };
  positive(noise_floor, "noise_floor");
  positive(chroma_threshold, "chroma_threshold");
  positive(brightness_threshold, "brightness_threshold");
  if (!(edge_spread >= 0 && edge_spread <= 10))
    throw Error(
        fmt::format("segmentation options: edge_spread must be in [0, 10] (got {})", edge_spread));
  if (!(shadow_min_brightness > 0 && shadow_min_brightness < 1))
    throw Error(
        fmt::format("segmentation options: shadow_min_brightness must be in (0, 1) (got {})",
                    shadow_min_brightness));
  if (!(highlight_max_brightness > 1 && std::isfinite(highlight_max_brightness)))
    throw Error(fmt::format("segmentation options: highlight_max_brightness must be > 1 (got {})",
                            highlight_max_brightness));
}

BackgroundModel::BackgroundModel(const std::vector<cv::Mat>& frames,
                                 const BackgroundOptions& options, const std::string& what)
    : options_(options), frames_(static_cast<int>(frames.size())) {
  options_.check();
  if (frames.empty()) throw Error(fmt::format("{}: no background image", what));
  const cv::Size size = frames[0].size();
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const cv::Mat& f = frames[i];
    if (f.empty() || f.type() != CV_8UC3)
      throw Error(
          fmt::format("{}: background image {} is not an 8-bit 3-channel (BGR) image", what, i));
    if (f.size() != size)
      throw Error(fmt::format("{}: background image {} is {}x{}, image 0 is {}x{}", what, i, f.cols,
                              f.rows, size.width, size.height));
  }
  // Per-pixel mean and, with several frames, the per-pixel variance pooled
  // over the three channels (one isotropic spread per pixel keeps the test
  // cheap and the model compact).
  cv::Mat sum = cv::Mat::zeros(size, CV_64FC3);
  cv::Mat sum2 = cv::Mat::zeros(size, CV_64FC3);
  for (const cv::Mat& f : frames) {
    cv::Mat d;
    f.convertTo(d, CV_64FC3);
    sum += d;
    sum2 += d.mul(d);
  }
  const double n = static_cast<double>(frames.size());
  cv::Mat mean64 = sum / n;
  mean64.convertTo(mean_f_, CV_32FC3);
  mean64.convertTo(mean_, CV_8UC3);  // saturating, rounded
  spread_.create(size, CV_32F);
  const double floor2 = options_.noise_floor * options_.noise_floor;
  // Local contrast: the largest per-channel morphological gradient, spread
  // over a 5x5 neighbourhood.
  cv::Mat contrast;
  {
    const cv::Mat k3 = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3));
    cv::Mat grad;
    cv::morphologyEx(mean_, grad, cv::MORPH_GRADIENT, k3);
    std::vector<cv::Mat> ch;
    cv::split(grad, ch);
    contrast = cv::max(cv::max(ch[0], ch[1]), ch[2]);
    cv::dilate(contrast, contrast, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(5, 5)));
  }
  for (int y = 0; y < size.height; ++y) {
    const auto* m = mean64.ptr<cv::Vec3d>(y);
    const auto* s2 = sum2.ptr<cv::Vec3d>(y);
    auto* out = spread_.ptr<float>(y);
    const auto* cst = contrast.ptr<std::uint8_t>(y);
    for (int x = 0; x < size.width; ++x) {
      double var = 0;
      for (int c = 0; c < 3; ++c) var += s2[x][c] / n - m[x][c] * m[x][c];
      var = frames.size() > 1 ? var / 3.0 * n / (n - 1) : 0.0;
      // A frame differs from the mean by the frame's noise plus the mean's
      // own error (variance / n).
      const double frame_var = std::max(var, floor2) * (1.0 + 1.0 / n);
      const double edge = options_.edge_spread * cst[x];
      out[x] = static_cast<float>(std::sqrt(frame_var + edge * edge));
    }
  }
  update_thresholds();
}

void BackgroundModel::update_thresholds() {
  chroma_k_.create(spread_.size(), CV_32F);
  quick_.create(spread_.size(), CV_8UC3);
  const float t = static_cast<float>(options_.chroma_threshold);
  const double tq =
      std::min(options_.chroma_threshold, options_.brightness_threshold) / std::sqrt(3.0);
  for (int y = 0; y < spread_.rows; ++y) {
    const float* s = spread_.ptr<float>(y);
    float* k = chroma_k_.ptr<float>(y);
    std::uint8_t* q = quick_.ptr<std::uint8_t>(y);
    for (int x = 0; x < spread_.cols; ++x) {
      k[x] = (t * s[x]) * (t * s[x]);
      // A small margin keeps float rounding at the bound on the slow path.
      const double bound = std::floor(tq * s[x] * 0.999 - 0.01);
      q[3 * x] = q[3 * x + 1] = q[3 * x + 2] =
          static_cast<std::uint8_t>(std::clamp(bound, 0.0, 255.0));
    }
  }
}

namespace {

// Function multi-versioning (an AVX2 clone picked at load time by an ifunc
// resolver). ThreadSanitizer instruments the resolver, which then runs before
// its runtime is up and crashes, so TSan builds get the baseline only.
#if defined(__SANITIZE_THREAD__)
#define HULLCAP_SEG_CLONES
#else
#define HULLCAP_SEG_CLONES __attribute__((target_clones("avx2", "default")))
#endif

// The distortion test over n pixels. With E = mean + 1 and I = pixel + 1 (the
// pedestal keeps a black background's direction defined):
//   alpha * |E|^2 = I.E,   CD^2 * |E|^2 = |I|^2 |E|^2 - (I.E)^2.
// Foreground: CD > tc * spread, or alpha outside [lo, hi] with a brightness
// change |alpha - 1| |E| above tb * spread. Written without divisions or
// square roots so the compiler vectorises it.
inline __attribute__((always_inline)) int classify_span(const std::uint8_t* __restrict img,
                                                        const std::uint8_t* __restrict mean,
                                                        const float* __restrict chroma_k,
                                                        std::uint8_t* __restrict out, int n,
                                                        float brightness_ratio, float lo,
                                                        float hi) {
  int count = 0;
  for (int x = 0; x < n; ++x) {
    const float i0 = static_cast<float>(img[3 * x]) + 1.0f;
    const float i1 = static_cast<float>(img[3 * x + 1]) + 1.0f;
    const float i2 = static_cast<float>(img[3 * x + 2]) + 1.0f;
    const float e0 = static_cast<float>(mean[3 * x]) + 1.0f;
    const float e1 = static_cast<float>(mean[3 * x + 1]) + 1.0f;
    const float e2 = static_cast<float>(mean[3 * x + 2]) + 1.0f;
    const float ee = e0 * e0 + e1 * e1 + e2 * e2;
    const float dot = i0 * e0 + i1 * e1 + i2 * e2;
    const float nn = i0 * i0 + i1 * i1 + i2 * i2;
    const float kc = chroma_k[x] * ee;
    const float d = dot - ee;
    const bool chroma = nn * ee - dot * dot > kc;
    const bool change = d * d > brightness_ratio * kc;
    const bool outside = (dot < lo * ee) | (dot > hi * ee);
    const bool fg = chroma | (change & outside);
    out[x] = fg ? 255 : 0;
    count += fg ? 1 : 0;
  }
  return count;
}

// A row, 32 pixels at a time. Both distortions are at most |I - E|, so a
// block whose every channel differs from the mean by at most the per-pixel
// bound `quick` (min(tc, tb) * spread / sqrt(3), rounded down) is background
// without the float test: same result, a fraction of the work on the
// (mostly background) image.
HULLCAP_SEG_CLONES int classify_row(const std::uint8_t* __restrict img,
                                    const std::uint8_t* __restrict mean,
                                    const std::uint8_t* __restrict quick,
                                    const float* __restrict chroma_k, std::uint8_t* __restrict out,
                                    int width, float brightness_ratio, float lo, float hi,
                                    bool fast_path) {
  constexpr int kBlock = 32;
  int count = 0;
  int x = 0;
  if (fast_path) {
    for (; x + kBlock <= width; x += kBlock) {
      const std::uint8_t* a = img + 3 * x;
      const std::uint8_t* b = mean + 3 * x;
      const std::uint8_t* q = quick + 3 * x;
      unsigned bad = 0;
      for (int k = 0; k < 3 * kBlock; ++k) {
        const std::uint8_t d = a[k] > b[k] ? a[k] - b[k] : b[k] - a[k];
        bad |= d > q[k] ? 1U : 0U;
      }
      if (bad == 0) {
        std::memset(out + x, 0, kBlock);
        continue;
      }
      count += classify_span(a, b, chroma_k + x, out + x, kBlock, brightness_ratio, lo, hi);
    }
  }
  count += classify_span(img + 3 * x, mean + 3 * x, chroma_k + x, out + x, width - x,
                         brightness_ratio, lo, hi);
  return count;
}

}  // namespace

int BackgroundModel::classify(const cv::Mat& bgr, cv::Mat& out, bool fast_path) const {
  HULLCAP_CHECK(bgr.type() == CV_8UC3 && bgr.size() == mean_.size(),
                "classify: frame {}x{} type {} vs model {}x{}", bgr.cols, bgr.rows, bgr.type(),
                mean_.cols, mean_.rows);
  HULLCAP_CHECK(out.type() == CV_8UC1 && out.size() == mean_.size(), "classify: bad output buffer");
  const float tb = static_cast<float>(options_.brightness_threshold);
  const float tc = static_cast<float>(options_.chroma_threshold);
  const float ratio = (tb * tb) / (tc * tc);
  const auto lo = static_cast<float>(options_.shadow_min_brightness);
  const auto hi = static_cast<float>(options_.highlight_max_brightness);
  int count = 0;
  for (int y = 0; y < bgr.rows; ++y)
    count += classify_row(bgr.ptr<std::uint8_t>(y), mean_.ptr<std::uint8_t>(y),
                          quick_.ptr<std::uint8_t>(y), chroma_k_.ptr<float>(y),
                          out.ptr<std::uint8_t>(y), bgr.cols, ratio, lo, hi, fast_path);
  return count;
}

int BackgroundModel::refine_edges(const cv::Mat& bgr, const std::vector<RowSpan>& spans,
                                  cv::Mat& silhouette, std::vector<cv::Point>& removed,
                                  double fraction) const {
  const int w = bgr.cols;
  const int h = bgr.rows;
  removed.clear();
  auto change = [&](int x, int y, int c) {
    return static_cast<int>(bgr.ptr<std::uint8_t>(y)[3 * x + c]) -
           static_cast<int>(mean_.ptr<std::uint8_t>(y)[3 * x + c]);
  };
  for (const RowSpan& s : spans) {
    const int y = s.y;
    const std::uint8_t* up = y > 0 ? silhouette.ptr<std::uint8_t>(y - 1) : nullptr;
    const std::uint8_t* down = y + 1 < h ? silhouette.ptr<std::uint8_t>(y + 1) : nullptr;
    for (int x = s.x0; x < s.x1; ++x) {
      const bool border = x == s.x0 || x == s.x1 - 1 || up == nullptr || down == nullptr ||
                          up[x] == 0 || down[x] == 0;
      if (!border) continue;
      // The most changed silhouette pixel nearby stands for the person.
      int best = -1;
      int bx = x, by = y;
      for (int yy = std::max(0, y - 2); yy <= std::min(h - 1, y + 2); ++yy) {
        const std::uint8_t* srow = silhouette.ptr<std::uint8_t>(yy);
        for (int xx = std::max(0, x - 2); xx <= std::min(w - 1, x + 2); ++xx) {
          if (srow[xx] == 0) continue;
          const int d0 = change(xx, yy, 0), d1 = change(xx, yy, 1), d2 = change(xx, yy, 2);
          const int m = d0 * d0 + d1 * d1 + d2 * d2;
          if (m > best) {
            best = m;
            bx = xx;
            by = yy;
          }
        }
      }
      const int p0 = change(x, y, 0), p1 = change(x, y, 1), p2 = change(x, y, 2);
      const int dot = p0 * change(bx, by, 0) + p1 * change(bx, by, 1) + p2 * change(bx, by, 2);
      if (static_cast<double>(dot) < fraction * best) removed.emplace_back(x, y);
    }
  }
  for (const cv::Point& p : removed) silhouette.ptr<std::uint8_t>(p.y)[p.x] = 0;
  return static_cast<int>(removed.size());
}

void BackgroundModel::adapt(const cv::Mat& bgr, const cv::Mat& mask, double rate) {
  HULLCAP_CHECK(rate >= 0 && rate < 1, "adapt: rate {} outside [0, 1)", rate);
  HULLCAP_CHECK(bgr.type() == CV_8UC3 && bgr.size() == mean_.size(), "adapt: bad frame");
  HULLCAP_CHECK(mask.type() == CV_8UC1 && mask.size() == mean_.size(), "adapt: bad mask");
  if (rate == 0) return;
  const auto r = static_cast<float>(rate);
  for (int y = 0; y < bgr.rows; ++y) {
    const std::uint8_t* img = bgr.ptr<std::uint8_t>(y);
    const std::uint8_t* m = mask.ptr<std::uint8_t>(y);
    float* mf = mean_f_.ptr<float>(y);
    std::uint8_t* mu = mean_.ptr<std::uint8_t>(y);
    for (int x = 0; x < bgr.cols; ++x) {
      if (m[x] != 0) continue;
      for (int c = 0; c < 3; ++c) {
        float& v = mf[3 * x + c];
        v += r * (static_cast<float>(img[3 * x + c]) - v);
        mu[3 * x + c] = cv::saturate_cast<std::uint8_t>(v);
      }
    }
  }
}

}  // namespace hullcap
