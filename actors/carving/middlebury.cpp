#include "actors/carving/middlebury.hpp"

#include "runtime/core/error.hpp"

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <fstream>
#include <sstream>

namespace hullcap {

std::vector<MiddleburyView> read_middlebury_par(const std::filesystem::path& file, int width,
                                                int height) {
  std::ifstream in(file);
  if (!in) throw Error(fmt::format("{}: cannot open Middlebury camera file", file.string()));
  std::string line;
  int line_no = 1;
  if (!std::getline(in, line)) throw Error(fmt::format("{}: empty file", file.string()));
  int count = 0;
  {
    std::istringstream s(line);
    if (!(s >> count) || count <= 0) {
      throw Error(
          fmt::format("{}:1: expected the number of images, got '{}'", file.string(), line));
    }
  }
  std::vector<MiddleburyView> views;
  while (static_cast<int>(views.size()) < count) {
    if (!std::getline(in, line)) {
      throw Error(
          fmt::format("{}: expected {} image lines, found {}", file.string(), count, views.size()));
    }
    ++line_no;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::istringstream s(line);
    MiddleburyView view;
    s >> view.image;
    double v[21];
    static const char* const kFields[21] = {"k11", "k12", "k13", "k21", "k22", "k23", "k31",
                                            "k32", "k33", "r11", "r12", "r13", "r21", "r22",
                                            "r23", "r31", "r32", "r33", "t1",  "t2",  "t3"};
    for (int i = 0; i < 21; ++i) {
      if (!(s >> v[i]) || !std::isfinite(v[i])) {
        throw Error(fmt::format("{}:{}: field {} ('{}'): expected a number", file.string(), line_no,
                                i + 2, kFields[i]));
      }
    }
    Camera& cam = view.camera;
    cam.name = view.image;
    cam.width = width;
    cam.height = height;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) {
        cam.K(r, c) = v[3 * r + c];
        cam.R(r, c) = v[9 + 3 * r + c];
      }
      cam.t(r) = v[18 + r];
    }
    if (cam.K(0, 0) <= 0 || cam.K(1, 1) <= 0 || cam.K(1, 0) != 0 || cam.K(2, 0) != 0 ||
        cam.K(2, 1) != 0 || cam.K(2, 2) != 1) {
      throw Error(
          fmt::format("{}:{}: K must be upper triangular with positive focal lengths and "
                      "k33 = 1",
                      file.string(), line_no));
    }
    const double orth = (cam.R * cam.R.transpose() - Eigen::Matrix3d::Identity()).norm();
    if (orth > 1e-4 || cam.R.determinant() < 0) {
      throw Error(fmt::format("{}:{}: R is not a rotation (|R R^T - I| = {:.2g})", file.string(),
                              line_no, orth));
    }
    views.push_back(view);
  }
  return views;
}

Rig to_rig(const std::vector<MiddleburyView>& views) {
  Rig rig;
  for (const auto& v : views) rig.cameras.push_back(v.camera);
  return rig;
}

cv::Mat black_background_silhouette(const cv::Mat& bgr, const SilhouetteOptions& o) {
  if (bgr.empty() || bgr.depth() != CV_8U) {
    throw Error("silhouette: expected an 8-bit image");
  }
  cv::Mat maxc;
  if (bgr.channels() == 1) {
    maxc = bgr;
  } else {
    std::vector<cv::Mat> ch;
    cv::split(bgr, ch);
    maxc = ch[0];
    for (std::size_t i = 1; i < ch.size() && i < 3; ++i) cv::max(maxc, ch[i], maxc);
  }
  cv::Mat mask;
  cv::threshold(maxc, mask, o.threshold * 255.0, 255, cv::THRESH_BINARY);
  if (o.dilate_px > 0) {
    cv::dilate(
        mask, mask,
        cv::getStructuringElement(cv::MORPH_RECT, {2 * o.dilate_px + 1, 2 * o.dilate_px + 1}));
  }
  if (o.erode_px > 0) {
    cv::erode(mask, mask,
              cv::getStructuringElement(cv::MORPH_RECT, {2 * o.erode_px + 1, 2 * o.erode_px + 1}));
  }
  return mask;
}

}  // namespace hullcap
