#include "actors/segmentation/skin_lut.hpp"
#include "actors/segmentation/skin_training.hpp"
#include "runtime/core/error.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>

namespace hullcap {
namespace {

namespace fs = std::filesystem;

fs::path temp_file(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / "hullcap_skin_test";
  fs::create_directories(dir);
  return dir / name;
}

void write_text(const fs::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(SkinTable, SaveLoadRoundTrip) {
  SkinTable t;
  t.bins = 8;
  t.threshold = 0.25;
  t.notes = {"unit test"};
  t.cells.resize(8 * 8 * 8);
  for (std::size_t i = 0; i < t.cells.size(); ++i) t.cells[i] = static_cast<std::uint8_t>(i * 7);
  const fs::path p = temp_file("roundtrip.bin");
  t.save(p);
  const SkinTable u = SkinTable::load(p);
  EXPECT_EQ(u.bins, 8);
  EXPECT_DOUBLE_EQ(u.threshold, 0.25);
  EXPECT_EQ(u.notes, t.notes);
  EXPECT_EQ(u.cells, t.cells);
}

TEST(SkinTable, MalformedFilesNameFileAndLine) {
  const fs::path p = temp_file("bad.bin");
  write_text(p, "not a table\n");
  EXPECT_NE(error_of([&] { SkinTable::load(p); }).find("bad.bin:1"), std::string::npos);
  write_text(p, "hullcap-skin-table 1\nspace rgb\nbins 7\nthreshold 0.5\nend\n");
  EXPECT_NE(error_of([&] { SkinTable::load(p); }).find("power of two"), std::string::npos);
  write_text(p, "hullcap-skin-table 1\nspace rgb\nbins 8\nthreshold 0.5\nend\nabc");
  EXPECT_NE(error_of([&] { SkinTable::load(p); }).find("expected 512 table bytes"),
            std::string::npos);
  write_text(p, "hullcap-skin-table 1\nspace hsv\n");
  EXPECT_NE(error_of([&] { SkinTable::load(p); }).find("bad.bin:2"), std::string::npos);
  write_text(p, "hullcap-skin-table 1\nspace rgb\nbins 8\n");
  EXPECT_NE(error_of([&] { SkinTable::load(p); }).find("no 'end'"), std::string::npos);
  write_text(p, "hullcap-skin-table 1\nspace rgb\ncolour 8\n");
  EXPECT_NE(error_of([&] { SkinTable::load(p); }).find("bad.bin:3"), std::string::npos);
  EXPECT_NE(error_of([&] { SkinTable::load(temp_file("missing.bin")); }).find("cannot open"),
            std::string::npos);
}

TEST(SkinClassifier, ShippedTableOnKnownColours) {
  const SkinClassifier skin(SkinTable::load(default_skin_table_path()));
  // Skin tones from light to dark (B, G, R).
  EXPECT_TRUE(skin.is_skin(140, 172, 224));
  EXPECT_TRUE(skin.is_skin(120, 150, 205));
  EXPECT_TRUE(skin.is_skin(96, 134, 198));
  EXPECT_TRUE(skin.is_skin(60, 90, 141));
  // Clothing and room colours.
  EXPECT_FALSE(skin.is_skin(170, 90, 40));    // blue
  EXPECT_FALSE(skin.is_skin(40, 160, 40));    // green
  EXPECT_FALSE(skin.is_skin(128, 128, 128));  // grey
  EXPECT_FALSE(skin.is_skin(0, 0, 0));
  EXPECT_FALSE(skin.is_skin(255, 255, 255));
  EXPECT_FALSE(skin.is_skin(200, 60, 200));  // magenta
}

TEST(SkinClassifier, ClassifiesOnlyInsideSpans) {
  SkinTable t;
  t.bins = 8;
  t.threshold = 0.5;
  t.cells.assign(512, 255);  // everything is "skin"
  const SkinClassifier c(t);
  cv::Mat bgr(10, 20, CV_8UC3, cv::Scalar(1, 2, 3));
  cv::Mat skin(10, 20, CV_8UC1, cv::Scalar(9));
  cv::Mat inside(10, 20, CV_8UC1, cv::Scalar(255));
  inside.at<std::uint8_t>(5, 7) = 0;  // cleared after the spans were made
  const int n = c.classify(bgr, {{2, 3, 8}, {5, 0, 20}}, inside, skin);
  EXPECT_EQ(n, 24);
  EXPECT_EQ(cv::countNonZero(skin), 24);
  EXPECT_EQ(skin.at<std::uint8_t>(5, 7), 0);
  EXPECT_EQ(skin.at<std::uint8_t>(2, 3), 255);
  EXPECT_EQ(skin.at<std::uint8_t>(2, 8), 0);
  EXPECT_EQ(skin.at<std::uint8_t>(0, 0), 0);
  SkinTable normrg = t;
  normrg.space = SkinSpace::kNormRg;
  EXPECT_THROW(SkinClassifier{normrg}, Error);
  EXPECT_THROW(SkinClassifier(t, 2.0), Error);
}

TEST(SkinSplit, NoColourInBothHalvesAndDeterministic) {
  std::vector<SkinSample> all;
  for (int b = 0; b < 256; b += 5)
    for (int g = 0; g < 256; g += 5)
      for (int r = 0; r < 256; r += 5)
        all.push_back({static_cast<std::uint8_t>(b), static_cast<std::uint8_t>(g),
                       static_cast<std::uint8_t>(r), 1, 0});
  std::vector<SkinSample> train, held;
  split_by_colour(all, train, held);
  std::set<std::uint32_t> a, h;
  for (const auto& s : train) a.insert(s.b | (s.g << 8) | (s.r << 16));
  for (const auto& s : held) h.insert(s.b | (s.g << 8) | (s.r << 16));
  for (std::uint32_t c : h) ASSERT_EQ(a.count(c), 0U);
  EXPECT_EQ(a.size() + h.size(), all.size());
  EXPECT_NEAR(static_cast<double>(h.size()) / all.size(), 0.5, 0.02);
  EXPECT_TRUE(is_held_out(10, 20, 30) == is_held_out(10, 20, 30));
}

TEST(SkinTraining, ReadsUciFormatAndMergesColours) {
  const fs::path p = temp_file("uci.txt");
  write_text(p, "74\t85\t123\t1\r\n74\t85\t123\t1\r\n74\t85\t123\t2\r\n10\t200\t30\t2\r\n");
  const auto s = read_uci_skin(p);
  ASSERT_EQ(s.size(), 2U);
  std::uint32_t skin = 0, non = 0;
  for (const auto& x : s) {
    skin += x.skin;
    non += x.non_skin;
  }
  EXPECT_EQ(skin, 2U);
  EXPECT_EQ(non, 2U);
  write_text(p, "74\t85\t123\t1\n74\t85\tx\t1\n");
  EXPECT_NE(error_of([&] { read_uci_skin(p); }).find("uci.txt:2"), std::string::npos);
  write_text(p, "74\t85\t300\t1\n");
  EXPECT_NE(error_of([&] { read_uci_skin(p); }).find("outside 0..255"), std::string::npos);
  write_text(p, "74\t85\t30\t3\n");
  EXPECT_NE(error_of([&] { read_uci_skin(p); }).find("label"), std::string::npos);
}

TEST(SkinTraining, SeparableColoursGiveAPerfectTable) {
  std::vector<SkinSample> train;
  for (int i = 0; i < 50; ++i) {
    train.push_back({60, 100, static_cast<std::uint8_t>(150 + i), 10, 0});  // "skin": reddish
    train.push_back({static_cast<std::uint8_t>(150 + i), 100, 60, 0, 10});  // "non-skin": bluish
  }
  SkinTrainOptions o;
  o.bins = 32;
  o.smoothing = 1.0;
  const SkinTable t = train_skin_table(train, o);
  const SkinRates r = skin_rates(t, train, t.threshold);
  EXPECT_DOUBLE_EQ(r.tpr, 1.0);
  EXPECT_DOUBLE_EQ(r.fpr, 0.0);
}

// The target, on the real set when the shared data is present:
// the shipped table reaches TPR >= 97 % at FPR <= 1 % on the held-out half.
TEST(SkinTraining, ShippedTableMeetsTargetOnHeldOutUciHalf) {
  const fs::path uci =
      fs::path(HULLCAP_SHARED_DATA_DIR) / "uci_skin_segmentation" / "Skin_NonSkin.txt";
  if (!fs::exists(uci)) GTEST_SKIP() << "no " << uci << " (shared data absent)";
  std::vector<SkinSample> train, held;
  split_by_colour(read_uci_skin(uci), train, held);
  const SkinTable t = SkinTable::load(default_skin_table_path());
  const SkinRates r = skin_rates(t, held, t.threshold);
  EXPECT_GE(r.tpr, 0.97);
  EXPECT_LE(r.fpr, 0.01);
}

}  // namespace
}  // namespace hullcap
