#include "actors/segmentation/synthetic.hpp"

#include <opencv2/imgproc.hpp>

#include <cmath>

namespace hullcap {

namespace {

void add_noise(cv::Mat& img, double sigma, cv::RNG& rng) {
  if (sigma <= 0) return;
  cv::Mat n(img.size(), CV_16SC3);
  rng.fill(n, cv::RNG::NORMAL, cv::Scalar::all(0), cv::Scalar::all(sigma));
  cv::Mat f;
  img.convertTo(f, CV_16SC3);
  f += n;
  f.convertTo(img, CV_8UC3);
}

}  // namespace

SyntheticScene make_synthetic_scene(const SyntheticOptions& o) {
  const int w = o.width;
  const int h = o.height;
  const double s = h / 480.0;  // drawing scale
  cv::RNG rng(o.seed);
  SyntheticScene out;

  // Room: a wall with a soft gradient and panels, a tiled floor below 70 %.
  cv::Mat clean(h, w, CV_8UC3);
  const int floor_y = static_cast<int>(0.7 * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      cv::Vec3b c;
      if (y < floor_y) {
        const double g =
            150 + 40 * std::sin(x * 0.01) + 20 * ((x / static_cast<int>(60 * s + 1)) % 2);
        c = {static_cast<uchar>(g * 0.85), static_cast<uchar>(g * 0.95), static_cast<uchar>(g)};
      } else {
        const int tile = static_cast<int>(40 * s) + 1;
        const bool odd = ((x / tile) + (y / tile)) % 2 != 0;
        c = odd ? cv::Vec3b{120, 150, 170} : cv::Vec3b{95, 120, 140};
      }
      clean.at<cv::Vec3b>(y, x) = c;
    }

  out.silhouette = cv::Mat::zeros(h, w, CV_8UC1);
  out.skin = cv::Mat::zeros(h, w, CV_8UC1);
  out.shadow = cv::Mat::zeros(h, w, CV_8UC1);
  const cv::Point c(static_cast<int>(w * (0.5 + o.offset)), static_cast<int>(h * 0.5));
  auto pt = [&](double dx, double dy) {
    return cv::Point(c.x + static_cast<int>(dx * s), c.y + static_cast<int>(dy * s));
  };
  auto sz = [&](double a, double b) {
    return cv::Size(static_cast<int>(a * s), static_cast<int>(b * s));
  };

  cv::Mat frame = clean.clone();
  // Shadow first (the person stands on it): same chromaticity, 60 % brightness.
  if (o.shadow) {
    cv::ellipse(out.shadow, pt(70, 205), sz(110, 22), 0, 0, 360, 255, cv::FILLED);
    cv::Mat darker;
    clean.convertTo(darker, -1, 0.6);
    darker.copyTo(frame, out.shadow);
  }
  auto paint = [&](const auto& draw, const cv::Scalar& colour, bool skin) {
    cv::Mat m = cv::Mat::zeros(h, w, CV_8UC1);
    draw(m);
    frame.setTo(colour, m);
    out.silhouette.setTo(255, m);
    out.skin.setTo(skin ? 255 : 0, m);
  };
  const cv::Scalar shirt(170, 90, 40), trousers(45, 40, 38), skin(120, 150, 205);
  // Legs, torso, arms, then face and hands on top.
  paint([&](cv::Mat& m) { cv::rectangle(m, pt(-45, 60), pt(-8, 215), 255, cv::FILLED); }, trousers,
        false);
  paint([&](cv::Mat& m) { cv::rectangle(m, pt(8, 60), pt(45, 215), 255, cv::FILLED); }, trousers,
        false);
  paint([&](cv::Mat& m) { cv::ellipse(m, pt(0, -20), sz(55, 90), 0, 0, 360, 255, cv::FILLED); },
        shirt, false);
  paint([&](cv::Mat& m) { cv::line(m, pt(-45, -80), pt(-110, 10), 255, static_cast<int>(22 * s)); },
        shirt, false);
  paint([&](cv::Mat& m) { cv::line(m, pt(45, -80), pt(120, -20), 255, static_cast<int>(22 * s)); },
        shirt, false);
  paint([&](cv::Mat& m) { cv::ellipse(m, pt(0, -140), sz(28, 36), 0, 0, 360, 255, cv::FILLED); },
        skin, true);
  paint([&](cv::Mat& m) { cv::ellipse(m, pt(-115, 25), sz(14, 18), 0, 0, 360, 255, cv::FILLED); },
        skin, true);
  paint([&](cv::Mat& m) { cv::ellipse(m, pt(128, -28), sz(14, 18), 0, 0, 360, 255, cv::FILLED); },
        skin, true);

  // Specks: a few pixels wide, away from the person; not in the true masks.
  for (int i = 0; i < o.specks; ++i) {
    const cv::Point p(rng.uniform(0, w), rng.uniform(0, h / 4));
    cv::circle(frame, p, std::max(1, static_cast<int>(2 * s)), cv::Scalar(20, 200, 20), cv::FILLED);
  }

  out.background = clean.clone();
  add_noise(out.background, o.noise, rng);
  add_noise(frame, o.noise, rng);
  out.frame = frame;
  return out;
}

}  // namespace hullcap
