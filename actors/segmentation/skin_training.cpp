#include "actors/segmentation/skin_training.hpp"

#include "runtime/core/error.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <string>
#include <unordered_map>

namespace hullcap {

namespace {

std::uint32_t pack(std::uint8_t b, std::uint8_t g, std::uint8_t r) {
  return static_cast<std::uint32_t>(b) | (static_cast<std::uint32_t>(g) << 8) |
         (static_cast<std::uint32_t>(r) << 16);
}

void merge(std::unordered_map<std::uint32_t, SkinSample>& map, std::uint8_t b, std::uint8_t g,
           std::uint8_t r, bool skin, std::uint32_t count) {
  SkinSample& s = map[pack(b, g, r)];
  s.b = b;
  s.g = g;
  s.r = r;
  (skin ? s.skin : s.non_skin) += count;
}

std::vector<SkinSample> sorted(const std::unordered_map<std::uint32_t, SkinSample>& map) {
  std::vector<SkinSample> out;
  out.reserve(map.size());
  for (const auto& [key, s] : map) out.push_back(s);
  std::sort(out.begin(), out.end(), [](const SkinSample& a, const SkinSample& b) {
    return pack(a.b, a.g, a.r) < pack(b.b, b.g, b.r);
  });
  return out;
}

// Separable Gaussian blur of a bins^dims histogram along each axis, with the
// mass beyond the edges dropped (colours outside 0..255 do not exist).
void blur(std::vector<double>& h, int bins, int dims, double sigma) {
  if (sigma <= 0) return;
  const int radius = static_cast<int>(std::ceil(3 * sigma));
  std::vector<double> k(2 * radius + 1);
  double sum = 0;
  for (int i = -radius; i <= radius; ++i)
    sum += k[i + radius] = std::exp(-0.5 * i * i / (sigma * sigma));
  for (double& v : k) v /= sum;
  std::vector<double> tmp(h.size());
  std::size_t stride = 1;
  for (int axis = 0; axis < dims; ++axis, stride *= static_cast<std::size_t>(bins)) {
    for (std::size_t i = 0; i < h.size(); ++i) {
      const int c = static_cast<int>((i / stride) % static_cast<std::size_t>(bins));
      double acc = 0;
      for (int d = -radius; d <= radius; ++d) {
        const int cc = c + d;
        if (cc < 0 || cc >= bins) continue;
        acc += k[d + radius] *
               h[i + static_cast<std::ptrdiff_t>(d) * static_cast<std::ptrdiff_t>(stride)];
      }
      tmp[i] = acc;
    }
    h.swap(tmp);
  }
}

}  // namespace

std::vector<SkinSample> read_uci_skin(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(fmt::format("{}: cannot open labelled skin pixels", path.string()));
  std::unordered_map<std::uint32_t, SkinSample> map;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    std::array<int, 4> v{};
    const char* p = line.data();
    const char* end = line.data() + line.size();
    for (int f = 0; f < 4; ++f) {
      while (p < end && (*p == '\t' || *p == ' ')) ++p;
      const auto [next, ec] = std::from_chars(p, end, v[f]);
      if (ec != std::errc() || next == p)
        throw Error(fmt::format("{}:{}: expected 4 integers B G R label, field {} is not a number",
                                path.string(), line_no, f + 1));
      p = next;
    }
    while (p < end && (*p == '\t' || *p == ' ')) ++p;
    if (p != end)
      throw Error(fmt::format("{}:{}: extra text after B G R label", path.string(), line_no));
    for (int f = 0; f < 3; ++f)
      if (v[f] < 0 || v[f] > 255)
        throw Error(
            fmt::format("{}:{}: colour value {} outside 0..255", path.string(), line_no, v[f]));
    if (v[3] != 1 && v[3] != 2)
      throw Error(fmt::format("{}:{}: label must be 1 (skin) or 2 (non-skin), got {}",
                              path.string(), line_no, v[3]));
    merge(map, static_cast<std::uint8_t>(v[0]), static_cast<std::uint8_t>(v[1]),
          static_cast<std::uint8_t>(v[2]), v[3] == 1, 1);
  }
  if (map.empty()) throw Error(fmt::format("{}: no labelled pixels", path.string()));
  return sorted(map);
}

void add_labelled_pixels(const cv::Mat& bgr, const cv::Mat& skin_mask, const cv::Mat& region,
                         std::vector<SkinSample>& samples) {
  HULLCAP_CHECK(bgr.type() == CV_8UC3 && skin_mask.type() == CV_8UC1 && region.type() == CV_8UC1 &&
                    bgr.size() == skin_mask.size() && bgr.size() == region.size(),
                "add_labelled_pixels: bad images");
  std::unordered_map<std::uint32_t, SkinSample> map;
  for (const SkinSample& s : samples) map[pack(s.b, s.g, s.r)] = s;
  for (int y = 0; y < bgr.rows; ++y) {
    const auto* p = bgr.ptr<cv::Vec3b>(y);
    const auto* s = skin_mask.ptr<std::uint8_t>(y);
    const auto* m = region.ptr<std::uint8_t>(y);
    for (int x = 0; x < bgr.cols; ++x)
      if (m[x] != 0) merge(map, p[x][0], p[x][1], p[x][2], s[x] != 0, 1);
  }
  samples = sorted(map);
}

bool is_held_out(std::uint8_t b, std::uint8_t g, std::uint8_t r) {
  // splitmix64 finaliser: a fixed, well-mixed hash of the packed colour.
  std::uint64_t z = pack(b, g, r) + 0x9E3779B97F4A7C15ULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  z ^= z >> 31;
  return (z & 1U) != 0;
}

void split_by_colour(const std::vector<SkinSample>& all, std::vector<SkinSample>& train,
                     std::vector<SkinSample>& held_out) {
  train.clear();
  held_out.clear();
  for (const SkinSample& s : all) (is_held_out(s.b, s.g, s.r) ? held_out : train).push_back(s);
}

void SkinTrainOptions::check() const {
  if (space == SkinSpace::kRgb && (bins < 8 || bins > 256 || (bins & (bins - 1)) != 0))
    throw Error(fmt::format(
        "skin training: bins must be a power of two in [8, 256] for rgb (got {})", bins));
  if (space == SkinSpace::kNormRg && (bins < 2 || bins > 256))
    throw Error(fmt::format("skin training: bins must be in [2, 256] (got {})", bins));
  if (!(smoothing >= 0 && smoothing <= 8))
    throw Error(
        fmt::format("skin training: smoothing must be in [0, 8] cells (got {})", smoothing));
  if (!(max_fpr > 0 && max_fpr < 1))
    throw Error(fmt::format("skin training: max_fpr must be in (0, 1) (got {})", max_fpr));
}

SkinTable train_skin_table(const std::vector<SkinSample>& train, const SkinTrainOptions& options) {
  options.check();
  SkinTable t;
  t.space = options.space;
  t.bins = options.bins;
  const int dims = options.space == SkinSpace::kRgb ? 3 : 2;
  std::size_t cells = 1;
  for (int d = 0; d < dims; ++d) cells *= static_cast<std::size_t>(options.bins);
  t.cells.assign(cells, 0);
  std::vector<double> hs(cells, 0.0), hn(cells, 0.0);
  double ns = 0, nn = 0;
  for (const SkinSample& s : train) {
    const std::size_t i = t.index(s.b, s.g, s.r);
    hs[i] += s.skin;
    hn[i] += s.non_skin;
    ns += s.skin;
    nn += s.non_skin;
  }
  if (ns == 0 || nn == 0) throw Error("skin training: need both skin and non-skin pixels");
  blur(hs, options.bins, dims, options.smoothing);
  blur(hn, options.bins, dims, options.smoothing);
  for (std::size_t i = 0; i < cells; ++i) {
    const double ps = hs[i] / ns;
    const double pn = hn[i] / nn;
    // A cell no training colour reached (after smoothing) is non-skin.
    if (ps + pn < 1e-12) continue;
    t.cells[i] = static_cast<std::uint8_t>(std::lround(255.0 * ps / (ps + pn)));
  }
  t.threshold = best_rates_at_fpr(t, train, options.max_fpr).threshold;
  return t;
}

SkinRates skin_rates(const SkinTable& table, const std::vector<SkinSample>& samples,
                     double threshold) {
  double tp = 0, fp = 0, ns = 0, nn = 0;
  const double t255 = threshold * 255.0 - 1e-9;
  for (const SkinSample& s : samples) {
    const std::uint8_t c = table.cells[table.index(s.b, s.g, s.r)];
    const bool skin = c > 0 && c >= t255;
    ns += s.skin;
    nn += s.non_skin;
    if (skin) {
      tp += s.skin;
      fp += s.non_skin;
    }
  }
  return {threshold, ns > 0 ? tp / ns : 0.0, nn > 0 ? fp / nn : 0.0};
}

SkinRates best_rates_at_fpr(const SkinTable& table, const std::vector<SkinSample>& samples,
                            double max_fpr) {
  // Pixel counts per quantised level, then a sweep from the top level down.
  std::array<double, 256> s{}, n{};
  double ns = 0, nn = 0;
  for (const SkinSample& x : samples) {
    const std::uint8_t c = table.cells[table.index(x.b, x.g, x.r)];
    s[c] += x.skin;
    n[c] += x.non_skin;
    ns += x.skin;
    nn += x.non_skin;
  }
  SkinRates best{1.0, 0.0, 0.0};
  double tp = 0, fp = 0;
  for (int level = 255; level >= 1; --level) {
    tp += s[level];
    fp += n[level];
    const double fpr = nn > 0 ? fp / nn : 0.0;
    const double tpr = ns > 0 ? tp / ns : 0.0;
    if (fpr <= max_fpr && tpr >= best.tpr) best = {level / 255.0, tpr, fpr};
  }
  return best;
}

}  // namespace hullcap
