// hullcap-train-skin: trains a skin look-up table from labelled pixels (the
// UCI skin set, optionally a studio take's frames and true masks), measures it
// beside the plain 32^3 RGB and 32^2 normalised-rg tables on the held-out half
// of a split by distinct colour, and writes the table.
#include "actors/segmentation/skin_lut.hpp"
#include "actors/segmentation/skin_training.hpp"
#include "runtime/core/error.hpp"

#include <fmt/format.h>
#include <CLI/CLI.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <filesystem>
#include <string>

namespace fs = std::filesystem;
using namespace hullcap;

namespace {

// Adds every frame of a studio take that has true masks:
// masks/cam<i>/<frame>_sil.png and _skin.png beside cam<i>/<frame>.<ext>.
int add_take(const fs::path& take, std::vector<SkinSample>& samples) {
  int frames = 0;
  const fs::path masks = take / "masks";
  if (!fs::is_directory(masks))
    throw Error(fmt::format("{}: no masks/ folder (write the take with --masks)", take.string()));
  for (const auto& cam : fs::directory_iterator(masks)) {
    if (!cam.is_directory()) continue;
    for (const auto& f : fs::directory_iterator(cam.path())) {
      const std::string name = f.path().filename().string();
      const auto pos = name.rfind("_sil.png");
      if (pos == std::string::npos || pos + 8 != name.size()) continue;
      const std::string stem = name.substr(0, pos);
      const fs::path skin_path = cam.path() / (stem + "_skin.png");
      fs::path image = take / cam.path().filename() / (stem + ".png");
      if (!fs::exists(image)) image = take / cam.path().filename() / (stem + ".jpg");
      const cv::Mat bgr = cv::imread(image.string(), cv::IMREAD_COLOR);
      const cv::Mat sil = cv::imread(f.path().string(), cv::IMREAD_GRAYSCALE);
      const cv::Mat skin = cv::imread(skin_path.string(), cv::IMREAD_GRAYSCALE);
      if (bgr.empty() || sil.empty() || skin.empty() || bgr.size() != sil.size() ||
          bgr.size() != skin.size())
        throw Error(fmt::format("{}: cannot read the frame and both masks of the same size",
                                image.string()));
      add_labelled_pixels(bgr, skin, sil, samples);
      ++frames;
    }
  }
  return frames;
}

void report(const char* name, const SkinTable& t, const std::vector<SkinSample>& held,
            double max_fpr) {
  const SkinRates at = skin_rates(t, held, t.threshold);
  const SkinRates best = best_rates_at_fpr(t, held, max_fpr);
  std::printf("%-34s %9.2f%% %8.3f%%   %9.2f%% %8.3f%%\n", name, 100 * at.tpr, 100 * at.fpr,
              100 * best.tpr, 100 * best.fpr);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "hullcap-train-skin: train the skin look-up table and measure it on held-out colours"};
  std::string uci =
      std::string(HULLCAP_SHARED_DATA_DIR) + "/uci_skin_segmentation/Skin_NonSkin.txt";
  std::vector<std::string> takes;
  std::string out;
  SkinTrainOptions o;
  o.bins = 64;
  o.smoothing = 1.0;
  o.max_fpr = 0.005;
  bool all = false;
  bool compare = false;
  app.add_option("--uci", uci, "UCI Skin_NonSkin.txt (B G R label per line)");
  app.add_option("--take", takes, "studio take(s) with true masks to add as labelled pixels");
  app.add_option("--out", out, "write the trained table here (e.g. data/skin/skin_table.bin)");
  app.add_option("--bins", o.bins, "RGB cells per axis (power of two)");
  app.add_option("--smooth", o.smoothing, "Gaussian smoothing of the histograms, in cells");
  app.add_option("--max-fpr", o.max_fpr, "training FPR the threshold is set to (fraction)");
  app.add_flag("--all", all, "train on every colour (default: the training half only)");
  app.add_flag("--compare", compare, "also measure the plain 32^3 RGB and 32^2 rg tables");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    std::vector<SkinSample> uci_all = read_uci_skin(uci);
    std::vector<SkinSample> train, held;
    split_by_colour(uci_all, train, held);
    std::printf("UCI: %zu distinct colours, %zu training / %zu held out (split by colour hash)\n",
                uci_all.size(), train.size(), held.size());
    std::vector<SkinSample> fit = all ? uci_all : train;
    int frames = 0;
    for (const std::string& t : takes) frames += add_take(t, fit);
    if (frames > 0) std::printf("studio: %d labelled frames added\n", frames);

    std::printf("%-34s %10s %9s   %10s %9s\n", "table (held-out half)", "TPR@thr", "FPR@thr",
                "TPR@<=1%", "FPR");
    if (compare) {
      SkinTrainOptions plain;
      plain.bins = 32;
      plain.max_fpr = 0.01;
      report("rgb 32^3 ratio", train_skin_table(train, plain), held, 0.01);
      SkinTrainOptions rg = plain;
      rg.space = SkinSpace::kNormRg;
      report("normalised rg 32^2 ratio", train_skin_table(train, rg), held, 0.01);
    }
    SkinTable t = train_skin_table(fit, o);
    report(fmt::format("rgb {}^3 smoothed {:.2g} (ours)", o.bins, o.smoothing).c_str(), t, held,
           0.01);
    if (!out.empty()) {
      t.notes = {
          fmt::format("trained by hullcap-train-skin: rgb {}^3, equal-prior ratio, Gaussian "
                      "smoothing {} cells, threshold at training FPR {}",
                      o.bins, o.smoothing, o.max_fpr),
          fmt::format("from the UCI Skin Segmentation data set (Bhatt & Dhall, CC BY 4.0), {} "
                      "colours{}",
                      all ? "all" : "training half (colour hash even)",
                      frames > 0 ? fmt::format(", plus {} studio frames", frames) : "")};
      t.save(out);
      std::printf("wrote %s (%zu cells, threshold %.4f)\n", out.c_str(), t.cells.size(),
                  t.threshold);
    }
  } catch (const Error& e) {
    std::fprintf(stderr, "hullcap-train-skin: %s\n", e.what());
    return 1;
  }
  return 0;
}
