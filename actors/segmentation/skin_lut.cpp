#include "actors/segmentation/skin_lut.hpp"

#include "runtime/core/error.hpp"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

namespace hullcap {

namespace {

constexpr const char* kMagic = "hullcap-skin-table 1";
constexpr const char* kTableFile = "skin/skin_table.bin";

int log2_exact(int v) {
  int b = 0;
  while ((1 << b) < v) ++b;
  return (1 << b) == v ? b : -1;
}

std::size_t cell_count(SkinSpace space, int bins) {
  const auto n = static_cast<std::size_t>(bins);
  return space == SkinSpace::kRgb ? n * n * n : n * n;
}

}  // namespace

std::size_t SkinTable::index(std::uint8_t b, std::uint8_t g, std::uint8_t r) const {
  if (space == SkinSpace::kRgb) {
    const auto n = static_cast<std::size_t>(bins);
    return ((static_cast<std::size_t>(r) * n / 256) * n + static_cast<std::size_t>(g) * n / 256) *
               n +
           static_cast<std::size_t>(b) * n / 256;
  }
  const int sum = b + g + r;
  const double rn = sum > 0 ? static_cast<double>(r) / sum : 1.0 / 3.0;
  const double gn = sum > 0 ? static_cast<double>(g) / sum : 1.0 / 3.0;
  const int ri = std::min(bins - 1, static_cast<int>(rn * bins));
  const int gi = std::min(bins - 1, static_cast<int>(gn * bins));
  return static_cast<std::size_t>(ri) * static_cast<std::size_t>(bins) +
         static_cast<std::size_t>(gi);
}

SkinTable SkinTable::load(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(fmt::format("{}: cannot open skin table", path.string()));
  SkinTable t;
  std::string line;
  int line_no = 0;
  bool have_space = false, have_bins = false, have_threshold = false, ended = false;
  while (std::getline(in, line)) {
    ++line_no;
    if (line_no == 1) {
      if (line != kMagic)
        throw Error(
            fmt::format("{}:1: expected '{}' (not a hullcap skin table)", path.string(), kMagic));
      continue;
    }
    if (line == "end") {
      ended = true;
      break;
    }
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    if (key == "space") {
      std::string v;
      ls >> v;
      if (v == "rgb")
        t.space = SkinSpace::kRgb;
      else if (v == "normrg")
        t.space = SkinSpace::kNormRg;
      else
        throw Error(fmt::format("{}:{}: space must be rgb or normrg (got '{}')", path.string(),
                                line_no, v));
      have_space = true;
    } else if (key == "bins") {
      if (!(ls >> t.bins) || t.bins < 2 || t.bins > 256)
        throw Error(
            fmt::format("{}:{}: bins must be an integer in [2, 256]", path.string(), line_no));
      have_bins = true;
    } else if (key == "threshold") {
      if (!(ls >> t.threshold) || !(t.threshold >= 0 && t.threshold <= 1))
        throw Error(
            fmt::format("{}:{}: threshold must be a number in [0, 1]", path.string(), line_no));
      have_threshold = true;
    } else if (key == "note") {
      std::string rest;
      std::getline(ls, rest);
      t.notes.push_back(rest.empty() ? rest : rest.substr(1));
    } else {
      throw Error(
          fmt::format("{}:{}: unknown header line '{}' (expected space, bins, threshold, "
                      "note or end)",
                      path.string(), line_no, line));
    }
  }
  if (line_no == 0) throw Error(fmt::format("{}: empty skin table file", path.string()));
  if (!ended)
    throw Error(fmt::format("{}: header has no 'end' line (truncated file?)", path.string()));
  if (!have_space || !have_bins || !have_threshold)
    throw Error(fmt::format("{}: header needs space, bins and threshold lines", path.string()));
  if (t.space == SkinSpace::kRgb && log2_exact(t.bins) < 3)
    throw Error(fmt::format("{}: rgb bins must be a power of two from 8 to 256 (got {})",
                            path.string(), t.bins));
  t.cells.resize(cell_count(t.space, t.bins));
  in.read(reinterpret_cast<char*>(t.cells.data()), static_cast<std::streamsize>(t.cells.size()));
  if (static_cast<std::size_t>(in.gcount()) != t.cells.size())
    throw Error(fmt::format("{}: expected {} table bytes after the header, found {}", path.string(),
                            t.cells.size(), in.gcount()));
  if (in.peek() != std::char_traits<char>::eof())
    throw Error(
        fmt::format("{}: extra bytes after the {} table bytes", path.string(), t.cells.size()));
  return t;
}

void SkinTable::save(const std::filesystem::path& path) const {
  HULLCAP_CHECK(cells.size() == cell_count(space, bins), "SkinTable::save: {} cells for bins {}",
                cells.size(), bins);
  std::ofstream out(path, std::ios::binary);
  if (!out) throw Error(fmt::format("{}: cannot write skin table", path.string()));
  out << kMagic << '\n'
      << "space " << (space == SkinSpace::kRgb ? "rgb" : "normrg") << '\n'
      << "bins " << bins << '\n'
      << "threshold " << fmt::format("{:.6f}", threshold) << '\n';
  for (const std::string& n : notes) out << "note " << n << '\n';
  out << "end\n";
  out.write(reinterpret_cast<const char*>(cells.data()),
            static_cast<std::streamsize>(cells.size()));
  if (!out) throw Error(fmt::format("{}: write failed", path.string()));
}

std::filesystem::path default_skin_table_path() {
  std::vector<std::filesystem::path> tried;
#ifdef HULLCAP_DATA_DIR
  tried.emplace_back(std::filesystem::path(HULLCAP_DATA_DIR) / kTableFile);
#endif
  std::array<char, 4096> buf{};
  const ssize_t len = ::readlink("/proc/self/exe", buf.data(), buf.size() - 1);
  if (len > 0) {
    const std::filesystem::path exe_dir =
        std::filesystem::path(std::string(buf.data(), static_cast<std::size_t>(len))).parent_path();
    tried.push_back(exe_dir / ".." / "data" / kTableFile);
    tried.push_back(exe_dir / ".." / "share" / "hullcap" / kTableFile);
  }
  tried.emplace_back(std::filesystem::path("/usr/share/hullcap") / kTableFile);
  std::string list;
  for (const auto& p : tried) {
    std::error_code ec;
    if (std::filesystem::is_regular_file(p, ec)) return p.lexically_normal();
    list += "\n  " + p.string();
  }
  throw Error("no skin table found (set the skin table path); looked in:" + list);
}

SkinClassifier::SkinClassifier(const SkinTable& table, double threshold) {
  if (table.space != SkinSpace::kRgb)
    throw Error("skin classifier: only rgb tables are applied at run time");
  const int bits = log2_exact(table.bins);
  if (bits < 3 || bits > 8)
    throw Error(fmt::format(
        "skin classifier: rgb bins must be a power of two from 8 to 256 (got {})", table.bins));
  HULLCAP_CHECK(table.cells.size() == cell_count(table.space, table.bins), "bad table size");
  threshold_ = threshold < 0 ? table.threshold : threshold;
  if (!(threshold_ >= 0 && threshold_ <= 1))
    throw Error(
        fmt::format("segmentation options: skin_threshold must be in [0, 1] (got {})", threshold_));
  bits_ = bits;
  shift_ = 8 - bits;
  // A cell is skin when its quantised probability reaches the threshold;
  // compare in the table's own 0..255 units so load/save round-trips exactly.
  const double t255 = threshold_ * 255.0;
  lut_.resize(table.cells.size());
  for (std::size_t i = 0; i < lut_.size(); ++i)
    lut_[i] = table.cells[i] > 0 && table.cells[i] >= t255 - 1e-9 ? 255 : 0;
}

int SkinClassifier::classify(const cv::Mat& bgr, const std::vector<RowSpan>& spans,
                             const cv::Mat& inside, cv::Mat& skin) const {
  HULLCAP_CHECK(!lut_.empty(), "SkinClassifier::classify on an empty classifier");
  HULLCAP_CHECK(bgr.type() == CV_8UC3 && skin.type() == CV_8UC1 && bgr.size() == skin.size() &&
                    inside.type() == CV_8UC1 && inside.size() == skin.size(),
                "SkinClassifier::classify: bad buffers");
  skin.setTo(0);
  int count = 0;
  const std::uint8_t* lut = lut_.data();
  for (const RowSpan& s : spans) {
    const std::uint8_t* p = bgr.ptr<std::uint8_t>(s.y) + 3 * s.x0;
    std::uint8_t* o = skin.ptr<std::uint8_t>(s.y);
    const std::uint8_t* in = inside.ptr<std::uint8_t>(s.y);
    for (int x = s.x0; x < s.x1; ++x, p += 3) {
      const std::uint8_t v = lut[cell(p[0], p[1], p[2])] & (in[x] != 0 ? 255 : 0);
      o[x] = v;
      count += v & 1;
    }
  }
  return count;
}

}  // namespace hullcap
