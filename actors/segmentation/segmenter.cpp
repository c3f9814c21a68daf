#include "actors/segmentation/segmenter.hpp"

#include "runtime/core/clock.hpp"
#include "runtime/core/error.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

#include <cmath>
#include <utility>

namespace hullcap {

void SegmentationOptions::check() const {
  background.check();
  cleanup.check();
  if (!(adaptation_rate >= 0 && adaptation_rate < 1))
    throw Error(
        fmt::format("segmentation options: adaptation_rate must be in [0, 1) per frame (got {})",
                    adaptation_rate));
  if (!(edge_fraction >= 0 && edge_fraction <= 1))
    throw Error(fmt::format("segmentation options: edge_fraction must be in [0, 1] (got {})",
                            edge_fraction));
  if (!(covered_fraction > 0 && covered_fraction <= 1))
    throw Error(fmt::format("segmentation options: covered_fraction must be in (0, 1] (got {})",
                            covered_fraction));
  if (!(skin_threshold <= 1) || std::isnan(skin_threshold))
    throw Error(fmt::format(
        "segmentation options: skin_threshold must be in [0, 1], or < 0 for the table's (got {})",
        skin_threshold));
}

std::shared_ptr<const SkinClassifier> load_skin_classifier(const SegmentationOptions& options) {
  const std::filesystem::path path = options.skin_table.empty()
                                         ? default_skin_table_path()
                                         : std::filesystem::path(options.skin_table);
  return std::make_shared<const SkinClassifier>(SkinTable::load(path), options.skin_threshold);
}

namespace {

std::vector<cv::Mat> checked(const SegmentationOptions& options, std::vector<cv::Mat> frames) {
  options.check();
  return frames;
}

void ensure(cv::Mat& m, cv::Size size) {
  if (m.size() != size || m.type() != CV_8UC1 || !m.isContinuous()) m.create(size, CV_8UC1);
}

}  // namespace

Segmenter::Segmenter(const SegmentationOptions& options, const std::vector<cv::Mat>& backgrounds,
                     std::shared_ptr<const SkinClassifier> skin, std::string camera)
    : options_(options),
      camera_(std::move(camera)),
      background_(checked(options, backgrounds), options.background, camera_),
      cleaner_(options.cleanup),
      skin_(std::move(skin)) {
  if (options_.skin && (!skin_ || skin_->empty()))
    throw Error(fmt::format("{}: skin masks requested but no skin table given", camera_));
  raw_.create(background_.size(), CV_8UC1);
}

Segmenter::Segmenter(const SegmentationOptions& options, const std::vector<cv::Mat>& backgrounds,
                     std::string camera)
    : Segmenter(options, backgrounds, options.skin ? load_skin_classifier(options) : nullptr,
                std::move(camera)) {}

void Segmenter::segment(const cv::Mat& bgr, cv::Mat& silhouette, cv::Mat& skin,
                        SegmentStats* stats) {
  const std::int64_t t0 = monotonic_ns();
  const cv::Size size = background_.size();
  if (bgr.empty() || bgr.type() != CV_8UC3)
    throw Error(fmt::format("{}: frame is not an 8-bit 3-channel (BGR) image", camera_));
  if (bgr.size() != size)
    throw Error(fmt::format("{}: frame is {}x{}, its background is {}x{}", camera_, bgr.cols,
                            bgr.rows, size.width, size.height));
  ensure(silhouette, size);
  ensure(skin, size);

  SegmentStats s;
  s.foreground_pixels = background_.classify(bgr, raw_);
  const double area = static_cast<double>(size.area());
  if (s.foreground_pixels >= options_.covered_fraction * area) {
    // Camera covered (or the light changed): the test says nothing here.
    s.covered = true;
    silhouette.setTo(options_.covered_as_full ? 255 : 0);
    skin.setTo(0);
    s.silhouette_pixels = options_.covered_as_full ? size.area() : 0;
  } else {
    const CleanupStats c = cleaner_.run(raw_, silhouette);
    s.components = c.components;
    s.kept = c.kept;
    s.silhouette_pixels = c.pixels;
    if (options_.refine_edges)
      s.silhouette_pixels -= background_.refine_edges(bgr, cleaner_.spans(), silhouette, removed_,
                                                      options_.edge_fraction);
    if (options_.skin)
      s.skin_pixels = skin_->classify(bgr, cleaner_.spans(), silhouette, skin);
    else
      skin.setTo(0);
    if (options_.adaptation_rate > 0) background_.adapt(bgr, silhouette, options_.adaptation_rate);
  }
  s.empty = s.silhouette_pixels == 0;
  s.elapsed_ns = monotonic_ns() - t0;
  if (stats != nullptr) *stats = s;
}

int MaskSet::empty_count() const {
  int n = 0;
  for (const SegmentStats& s : stats) n += s.empty ? 1 : 0;
  return n;
}

int MaskSet::covered_count() const {
  int n = 0;
  for (const SegmentStats& s : stats) n += s.covered ? 1 : 0;
  return n;
}

MaskSetSegmenter::MaskSetSegmenter(const SegmentationOptions& options,
                                   const std::vector<std::vector<cv::Mat>>& backgrounds,
                                   const Rig* rig) {
  options.check();
  if (backgrounds.empty()) throw Error("segmentation: no cameras (no background images)");
  if (rig != nullptr && rig->size() != static_cast<int>(backgrounds.size()))
    throw Error(
        fmt::format("segmentation: the rig has {} cameras but background images were given "
                    "for {}",
                    rig->size(), backgrounds.size()));
  auto skin = options.skin ? load_skin_classifier(options) : nullptr;
  cameras_.reserve(backgrounds.size());
  for (std::size_t i = 0; i < backgrounds.size(); ++i) {
    std::string name = rig != nullptr && !rig->cameras[i].name.empty()
                           ? rig->cameras[i].name
                           : fmt::format("camera {}", i);
    if (rig != nullptr) {
      const Camera& cam = rig->cameras[i];
      for (std::size_t k = 0; k < backgrounds[i].size(); ++k) {
        const cv::Mat& b = backgrounds[i][k];
        if (b.cols != cam.width || b.rows != cam.height)
          throw Error(fmt::format("{}: background image {} is {}x{} but the rig says {}x{}", name,
                                  k, b.cols, b.rows, cam.width, cam.height));
      }
    }
    cameras_.emplace_back(options, backgrounds[i], skin, std::move(name));
  }
}

void MaskSetSegmenter::segment(const std::vector<cv::Mat>& frames, MaskSet& out) {
  if (frames.size() != cameras_.size())
    throw Error(
        fmt::format("segmentation: {} frames for {} cameras", frames.size(), cameras_.size()));
  out.silhouettes.resize(cameras_.size());
  out.skins.resize(cameras_.size());
  out.stats.resize(cameras_.size());
  // One task per camera; the simple partitioner never splits or batches
  // them (a camera is the unit of work).
  tbb::parallel_for(
      tbb::blocked_range<std::size_t>(0, cameras_.size(), 1),
      [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t i = r.begin(); i < r.end(); ++i)
          cameras_[i].segment(frames[i], out.silhouettes[i], out.skins[i], &out.stats[i]);
      },
      tbb::simple_partitioner());
}

}  // namespace hullcap
