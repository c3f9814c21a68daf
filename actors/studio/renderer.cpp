#include "actors/studio/renderer.hpp"

#include "runtime/core/error.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

namespace hullcap {

namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;
using Eigen::Vector3f;

std::uint64_t mix(std::uint64_t x) {
  // splitmix64 finaliser: decorrelates seeds, frame numbers and lattice points.
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

double hash01(std::int64_t a, std::int64_t b, std::uint64_t salt) {
  const std::uint64_t h = mix(static_cast<std::uint64_t>(a) * 0x100000001b3ULL ^
                              mix(static_cast<std::uint64_t>(b) ^ salt));
  return static_cast<double>(h >> 11) * (1.0 / 9007199254740992.0);
}

// Smooth 2D value noise in [0, 1].
double value_noise(double x, double y, std::uint64_t salt) {
  const double fx = std::floor(x), fy = std::floor(y);
  const auto ix = static_cast<std::int64_t>(fx), iy = static_cast<std::int64_t>(fy);
  double tx = x - fx, ty = y - fy;
  tx = tx * tx * (3 - 2 * tx);
  ty = ty * ty * (3 - 2 * ty);
  const double a = hash01(ix, iy, salt), b = hash01(ix + 1, iy, salt);
  const double c = hash01(ix, iy + 1, salt), d = hash01(ix + 1, iy + 1, salt);
  return (a + (b - a) * tx) * (1 - ty) + (c + (d - c) * tx) * ty;
}

// The room: floor z = 0, walls at |x|, |y| = kRoomHalf, ceiling kCeiling.
constexpr double kRoomHalf = 4.5;  // metres
constexpr double kCeiling = 2.8;   // metres

Vector3f rgb(double r, double g, double b) {
  return Vector3f(static_cast<float>(r), static_cast<float>(g), static_cast<float>(b)) / 255.0f;
}

Vector3f floor_colour(double x, double y) {
  constexpr double kTile = 0.4, kGrout = 0.012;
  const double tx = std::floor(x / kTile), ty = std::floor(y / kTile);
  const double fx = x - tx * kTile, fy = y - ty * kTile;
  const auto ix = static_cast<std::int64_t>(tx), iy = static_cast<std::int64_t>(ty);
  Vector3f c;
  if (fx < kGrout || fy < kGrout) {
    c = rgb(88, 88, 86);
  } else {
    c = ((ix + iy) & 1) ? rgb(158, 156, 150) : rgb(118, 121, 126);
    c *= static_cast<float>(0.92 + 0.12 * hash01(ix, iy, 11) +
                            0.08 * value_noise(x * 25, y * 25, 12));
  }
  // A ceiling light over the centre of the room.
  const double light = 0.8 + 0.25 * std::exp(-(x * x + y * y) / 10.0);
  return c * static_cast<float>(light);
}

// u: horizontal coordinate along the wall, z: height; wall in 0..3.
Vector3f wall_colour(int wall, double u, double z) {
  // Wall colours keep G >= R so that no wall reads as skin to a classifier
  // trained on real skin (a beige wall would).
  static const Vector3f kWall[4] = {rgb(118, 140, 124), rgb(122, 128, 152), rgb(126, 140, 118),
                                    rgb(140, 140, 142)};
  static const Vector3f kPoster[5] = {rgb(180, 40, 40), rgb(230, 200, 40), rgb(40, 150, 70),
                                      rgb(40, 160, 190), rgb(120, 60, 150)};
  const auto salt = static_cast<std::uint64_t>(wall) * 7919;
  if (z < 0.12) return rgb(62, 62, 68);  // skirting board
  Vector3f c = kWall[wall];
  c *= static_cast<float>(0.86 + 0.1 * value_noise(u * 1.5, z * 1.5, salt + 1) +
                          0.06 * value_noise(u * 12, z * 12, salt + 2));
  // Panel joints every 1.2 m.
  const double panel = u / 1.2 - std::floor(u / 1.2);
  if (panel < 0.012) c *= 0.8f;
  // Two posters per wall with stripes, and a dark green door on wall 2.
  for (int k = 0; k < 2; ++k) {
    const double cu = -2.0 + 3.2 * k + 0.6 * hash01(wall, k, 5);
    const double cz = 1.35 + 0.2 * hash01(wall, k, 6);
    const double hw = 0.35 + 0.15 * hash01(wall, k, 7), hh = 0.3 + 0.1 * hash01(wall, k, 8);
    if (std::abs(u - cu) < hw && std::abs(z - cz) < hh) {
      const int colour = static_cast<int>(hash01(wall, k, 9) * 5) % 5;
      const bool stripe = std::fmod(std::abs(u - cu + z - cz) * 8, 1.0) < 0.5;
      return stripe ? kPoster[colour] : kPoster[(colour + 2) % 5];
    }
  }
  if (wall == 2 && std::abs(u - 1.0) < 0.45 && z < 2.05) return rgb(40, 80, 60);
  return c * static_cast<float>(0.8 + 0.12 * z / kCeiling);
}

// Colour (RGB 0..1) of the room along a ray, and the floor point if the ray ends on the floor.
Vector3f room_colour(const Vector3d& o, const Vector3d& d, Vector2d* floor_xy) {
  double best = std::numeric_limits<double>::infinity();
  int what = -1;  // 0..3 walls, 4 floor, 5 ceiling
  auto plane = [&](double origin, double dir, double at, int id) {
    if (std::abs(dir) < 1e-12) return;
    const double t = (at - origin) / dir;
    if (t > 1e-9 && t < best) {
      best = t;
      what = id;
    }
  };
  plane(o.x(), d.x(), kRoomHalf, 0);
  plane(o.y(), d.y(), kRoomHalf, 1);
  plane(o.x(), d.x(), -kRoomHalf, 2);
  plane(o.y(), d.y(), -kRoomHalf, 3);
  plane(o.z(), d.z(), 0.0, 4);
  plane(o.z(), d.z(), kCeiling, 5);
  if (floor_xy) *floor_xy = Vector2d(std::nan(""), std::nan(""));
  if (what < 0) return rgb(0, 0, 0);
  const Vector3d p = o + best * d;
  switch (what) {
    case 0:
      return wall_colour(0, p.y(), p.z());
    case 1:
      return wall_colour(1, -p.x(), p.z());
    case 2:
      return wall_colour(2, -p.y(), p.z());
    case 3:
      return wall_colour(3, p.x(), p.z());
    case 4:
      if (floor_xy) *floor_xy = p.head<2>();
      return floor_colour(p.x(), p.y());
    default:
      return rgb(212, 212, 206) *
             static_cast<float>(0.95 + 0.05 * value_noise(p.x() * 3, p.y() * 3, 99));
  }
}

struct ScreenBox {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // [x0, x1) x [y0, y1)
  [[nodiscard]] bool empty() const { return x1 <= x0 || y1 <= y0; }
};

// Pixel rectangle covering the projection of a world box (with distortion).
ScreenBox screen_box(const Camera& cam, const Vector3d& bmin, const Vector3d& bmax) {
  const ScreenBox full{0, 0, cam.width, cam.height};
  Vector2d nmin(INFINITY, INFINITY), nmax(-INFINITY, -INFINITY);
  for (int i = 0; i < 8; ++i) {
    const Vector3d corner((i & 1) ? bmax.x() : bmin.x(), (i & 2) ? bmax.y() : bmin.y(),
                          (i & 4) ? bmax.z() : bmin.z());
    const Vector3d c = cam.to_camera(corner);
    if (c.z() < 0.05) return full;
    const Vector2d n(c.x() / c.z(), c.y() / c.z());
    nmin = nmin.cwiseMin(n);
    nmax = nmax.cwiseMax(n);
  }
  // The pinhole projection of a box is the hull of its corners; the lens then
  // bends the rectangle's edges, so sample them.
  Vector2d pmin(INFINITY, INFINITY), pmax(-INFINITY, -INFINITY);
  constexpr int kSamples = 6;
  for (int k = 0; k <= kSamples; ++k) {
    const double f = static_cast<double>(k) / kSamples;
    const Vector2d pts[4] = {{nmin.x() + f * (nmax.x() - nmin.x()), nmin.y()},
                             {nmin.x() + f * (nmax.x() - nmin.x()), nmax.y()},
                             {nmin.x(), nmin.y() + f * (nmax.y() - nmin.y())},
                             {nmax.x(), nmin.y() + f * (nmax.y() - nmin.y())}};
    for (const Vector2d& n : pts) {
      const Vector2d d = cam.distort(n);
      const Vector2d px(cam.K(0, 0) * d.x() + cam.K(0, 1) * d.y() + cam.K(0, 2),
                        cam.K(1, 1) * d.y() + cam.K(1, 2));
      pmin = pmin.cwiseMin(px);
      pmax = pmax.cwiseMax(px);
    }
  }
  ScreenBox b;
  b.x0 = std::max(0, static_cast<int>(std::floor(pmin.x())) - 2);
  b.y0 = std::max(0, static_cast<int>(std::floor(pmin.y())) - 2);
  b.x1 = std::min(cam.width, static_cast<int>(std::ceil(pmax.x())) + 3);
  b.y1 = std::min(cam.height, static_cast<int>(std::ceil(pmax.y())) + 3);
  return b;
}

// dst[i] = clamp(dst[i] + noise[i], 0, 255); written so that GCC vectorises it.
void add_saturated(unsigned char* __restrict dst, const std::int8_t* __restrict noise,
                   std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    const std::int16_t v = static_cast<std::int16_t>(dst[i] + noise[i]);
    dst[i] = static_cast<unsigned char>(std::min<std::int16_t>(std::max<std::int16_t>(v, 0), 255));
  }
}

double smoothstep01(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3 - 2 * x);
}

// Darkness (0..1) a primitive casts on floor point (x, y) under soft light from above.
double occlusion(const Primitive& p, const Vector2d& q) {
  double signed_dist = 0, height = 0;
  if (p.kind == Primitive::Kind::kRoundCone) {
    const RoundCone& c = p.cone;
    const Vector2d a = c.a.head<2>(), ab = c.b.head<2>() - a;
    double s = 0;
    if (ab.squaredNorm() > 1e-6) {
      s = std::clamp((q - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
    } else {
      s = c.a.z() - c.ra < c.b.z() - c.rb ? 0.0 : 1.0;  // vertical: the lower end
    }
    const double r = c.ra + s * (c.rb - c.ra);
    signed_dist = (q - (a + s * ab)).norm() - r;
    height = c.a.z() + s * (c.b.z() - c.a.z()) - r;
  } else {
    const Ellipsoid& e = p.ellipsoid;
    // Orthographic shadow along z of the quadric x^T Q x <= 1: the Schur
    // complement of Q's zz entry.
    const Eigen::Matrix3d Q =
        e.axes * e.radii.cwiseProduct(e.radii).cwiseInverse().asDiagonal() * e.axes.transpose();
    const Eigen::Matrix2d Q2 =
        Q.topLeftCorner<2, 2>() - Q.topRightCorner<2, 1>() * Q.bottomLeftCorner<1, 2>() / Q(2, 2);
    const Vector2d v = q - e.centre.head<2>();
    const double val = std::sqrt(std::max(0.0, v.dot(Q2 * v)));
    const double rho = val > 1e-9 ? v.norm() / val : e.radii.minCoeff();
    signed_dist = (val - 1.0) * rho;
    height = p.box_min.z();
  }
  height = std::max(0.0, height);
  const double soft = 0.04 + 0.3 * height;  // penumbra widens with height
  return std::exp(-height / 0.9) * smoothstep01(0.5 - signed_dist / (2 * soft));
}

}  // namespace

void RenderOptions::check() const {
  if (!(noise >= 0 && noise <= 40)) {
    throw Error(fmt::format("render: noise must be in [0, 40] 8-bit levels, got {}", noise));
  }
  if (!(shadow_strength >= 0 && shadow_strength <= 1)) {
    throw Error(fmt::format("render: shadow_strength must be in [0, 1], got {}", shadow_strength));
  }
  if (!(gain_jitter >= 0 && gain_jitter <= 0.5)) {
    throw Error(fmt::format("render: gain_jitter must be in [0, 0.5], got {}", gain_jitter));
  }
  if (!(white_balance_jitter >= 0 && white_balance_jitter <= 0.5)) {
    throw Error(fmt::format("render: white_balance_jitter must be in [0, 0.5], got {}",
                            white_balance_jitter));
  }
  body.check();
}

float ShadowMap::sample(double x, double y) const {
  if (nx < 2 || ny < 2) return 0.0f;
  const double gx = (x - min.x()) / cell - 0.5, gy = (y - min.y()) / cell - 0.5;
  if (gx < 0 || gy < 0 || gx >= nx - 1 || gy >= ny - 1) return 0.0f;
  const int ix = static_cast<int>(gx), iy = static_cast<int>(gy);
  const auto fx = static_cast<float>(gx - ix), fy = static_cast<float>(gy - iy);
  const float* row = darkness.data() + static_cast<std::size_t>(iy) * nx + ix;
  const float a = row[0] + (row[1] - row[0]) * fx;
  const float b = row[nx] + (row[nx + 1] - row[nx]) * fx;
  return a + (b - a) * fy;
}

Renderer::Renderer(Rig rig, RenderOptions options) : rig_(std::move(rig)), options_(options) {
  options_.check();
  if (rig_.size() < 1) throw Error("render: the rig has no cameras");
  albedo_ = material_albedos(options_.body.skin_tone);
  std::mt19937_64 rng(mix(options_.seed ^ 0x5eedULL));
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  std::size_t max_bytes = 0;
  cams_.resize(static_cast<std::size_t>(rig_.size()));
  for (int c = 0; c < rig_.size(); ++c) {
    const Camera& cam = rig_.cameras[static_cast<std::size_t>(c)];
    if (cam.width < 1 || cam.height < 1) {
      throw Error(fmt::format("render: camera {} has no image size", c));
    }
    CameraData& cd = cams_[static_cast<std::size_t>(c)];
    cd.centre = cam.centre();
    const float gain = static_cast<float>(1.0 + options_.gain_jitter * uni(rng));
    const float red = static_cast<float>(1.0 + options_.white_balance_jitter * uni(rng));
    const float blue = static_cast<float>(1.0 + options_.white_balance_jitter * uni(rng));
    cd.gain_bgr = Vector3f(blue, 1.0f, red) * gain;
    const auto n = static_cast<std::size_t>(cam.width) * static_cast<std::size_t>(cam.height);
    max_bytes = std::max(max_bytes, n * 3);
    cd.rays.resize(n);
    cd.floor_xy.resize(n);
    cd.background.create(cam.height, cam.width, CV_8UC3);
    const int w = cam.width, h = cam.height;
    tbb::parallel_for(tbb::blocked_range<int>(0, h), [&](const tbb::blocked_range<int>& r) {
      for (int y = r.begin(); y < r.end(); ++y) {
        for (int x = 0; x < w; ++x) {
          cd.rays[static_cast<std::size_t>(y) * w + x] = cam.ray(Vector2d(x, y)).cast<float>();
        }
      }
    });
    // Room colour at the pixel corners too (rays from the four neighbouring
    // pixel rays): averaging them with the centre softens texture aliasing.
    const auto ray_at = [&](int x, int y) {
      x = std::clamp(x, 0, w - 1);
      y = std::clamp(y, 0, h - 1);
      return cd.rays[static_cast<std::size_t>(y) * w + x].cast<double>();
    };
    std::vector<Vector3f> corner(static_cast<std::size_t>(w + 1) * (h + 1));
    tbb::parallel_for(tbb::blocked_range<int>(0, h + 1), [&](const tbb::blocked_range<int>& r) {
      for (int y = r.begin(); y < r.end(); ++y) {
        for (int x = 0; x <= w; ++x) {
          const Vector3d ray =
              (ray_at(x - 1, y - 1) + ray_at(x, y - 1) + ray_at(x - 1, y) + ray_at(x, y))
                  .normalized();
          corner[static_cast<std::size_t>(y) * (w + 1) + x] = room_colour(cd.centre, ray, nullptr);
        }
      }
    });
    tbb::parallel_for(tbb::blocked_range<int>(0, h), [&](const tbb::blocked_range<int>& r) {
      for (int y = r.begin(); y < r.end(); ++y) {
        auto* out = cd.background.ptr<cv::Vec3b>(y);
        for (int x = 0; x < w; ++x) {
          const std::size_t i = static_cast<std::size_t>(y) * w + x;
          Vector2d floor;
          Vector3f colour = 0.5f * room_colour(cd.centre, cd.rays[i].cast<double>(), &floor);
          cd.floor_xy[i] = floor.cast<float>();
          const std::size_t c0 = static_cast<std::size_t>(y) * (w + 1) + x;
          colour +=
              0.125f * (corner[c0] + corner[c0 + 1] + corner[c0 + w + 1] + corner[c0 + w + 2]);
          for (int ch = 0; ch < 3; ++ch) {
            // Image channels are BGR; colour is RGB.
            const float v = colour[2 - ch] * cd.gain_bgr[ch] * 255.0f;
            out[x][ch] = static_cast<unsigned char>(std::clamp(v + 0.5f, 0.0f, 255.0f));
          }
        }
      }
    });
  }
  if (options_.noise > 0) {
    noise_table_.resize(2 * max_bytes + 4096);
    std::mt19937_64 nrng(mix(options_.seed ^ 0x9015eULL));
    std::normal_distribution<double> normal(0.0, options_.noise);
    for (auto& v : noise_table_) {
      v = static_cast<std::int8_t>(std::clamp(std::lround(normal(nrng)), -127L, 127L));
    }
  }
}

const cv::Mat& Renderer::clean_background(int camera) const {
  HULLCAP_CHECK(camera >= 0 && camera < rig_.size(), "camera {} out of range", camera);
  return cams_[static_cast<std::size_t>(camera)].background;
}

Eigen::Vector3f Renderer::camera_gain(int camera) const {
  HULLCAP_CHECK(camera >= 0 && camera < rig_.size(), "camera {} out of range", camera);
  return cams_[static_cast<std::size_t>(camera)].gain_bgr;
}

Scene Renderer::prepare(const BodyPose& pose) const {
  return prepare(build_body(pose, options_.body));
}

Scene Renderer::prepare(Body body) const {
  Scene scene;
  scene.body = std::move(body);
  if (!options_.shadows || scene.body.primitives.empty()) return scene;
  Vector2d lo(INFINITY, INFINITY), hi(-INFINITY, -INFINITY);
  for (const Primitive& p : scene.body.primitives) {
    lo = lo.cwiseMin(p.box_min.head<2>());
    hi = hi.cwiseMax(p.box_max.head<2>());
  }
  lo -= Vector2d::Constant(0.35);
  hi += Vector2d::Constant(0.35);
  ShadowMap& sm = scene.shadow;
  sm.cell = std::max(0.02, std::max(hi.x() - lo.x(), hi.y() - lo.y()) / 160.0);
  sm.min = lo;
  sm.nx = static_cast<int>(std::ceil((hi.x() - lo.x()) / sm.cell)) + 1;
  sm.ny = static_cast<int>(std::ceil((hi.y() - lo.y()) / sm.cell)) + 1;
  sm.darkness.assign(static_cast<std::size_t>(sm.nx) * sm.ny, 0.0f);
  const auto& prims = scene.body.primitives;
  tbb::parallel_for(tbb::blocked_range<int>(0, sm.ny), [&](const tbb::blocked_range<int>& r) {
    for (int y = r.begin(); y < r.end(); ++y) {
      for (int x = 0; x < sm.nx; ++x) {
        const Vector2d q = sm.min + Vector2d(x + 0.5, y + 0.5) * sm.cell;
        double light = 1.0;
        for (const Primitive& p : prims) light *= 1.0 - occlusion(p, q);
        sm.darkness[static_cast<std::size_t>(y) * sm.nx + x] = static_cast<float>(1.0 - light);
      }
    }
  });
  return scene;
}

void Renderer::shade_shadows(const ShadowMap& sm, int camera, cv::Mat& bgr) const {
  if (sm.nx < 2 || sm.ny < 2) return;
  const Camera& cam = rig_.cameras[static_cast<std::size_t>(camera)];
  const CameraData& cd = cams_[static_cast<std::size_t>(camera)];
  const Vector3d lo(sm.min.x(), sm.min.y(), 0.0);
  const Vector3d hi(sm.min.x() + sm.nx * sm.cell, sm.min.y() + sm.ny * sm.cell, 0.0);
  const ScreenBox box = screen_box(cam, lo, hi);
  if (box.empty()) return;
  const auto strength = static_cast<float>(options_.shadow_strength);
  tbb::parallel_for(tbb::blocked_range<int>(box.y0, box.y1), [&](const tbb::blocked_range<int>& r) {
    for (int y = r.begin(); y < r.end(); ++y) {
      auto* row = bgr.ptr<cv::Vec3b>(y);
      for (int x = box.x0; x < box.x1; ++x) {
        const Eigen::Vector2f& f = cd.floor_xy[static_cast<std::size_t>(y) * cam.width + x];
        if (std::isnan(f.x())) continue;
        const float s = sm.sample(f.x(), f.y());
        if (s <= 1e-3f) continue;
        const float k = 1.0f - strength * s;
        for (int ch = 0; ch < 3; ++ch) {
          row[x][ch] = static_cast<unsigned char>(static_cast<float>(row[x][ch]) * k + 0.5f);
        }
      }
    }
  });
}

void Renderer::add_noise(cv::Mat& bgr, int camera, std::uint64_t frame, std::uint64_t kind) const {
  if (noise_table_.empty()) return;
  const std::size_t bytes = bgr.total() * bgr.elemSize();
  HULLCAP_CHECK(bgr.isContinuous() && bytes <= noise_table_.size() / 2, "noise: bad image");
  // A fresh window of the Gaussian table per (frame, camera, kind): cheap and
  // deterministic, with no visible repetition between frames.
  const std::uint64_t key = mix(mix(options_.seed) ^ mix(frame * 0x9E37ULL + kind) ^
                                mix(static_cast<std::uint64_t>(camera) + 0x51ULL));
  const std::size_t offset = key % (noise_table_.size() - bytes);
  const std::int8_t* noise = noise_table_.data() + offset;
  unsigned char* data = bgr.data;
  const std::size_t row_bytes = static_cast<std::size_t>(bgr.cols) * 3;
  tbb::parallel_for(tbb::blocked_range<int>(0, bgr.rows, 16),
                    [&](const tbb::blocked_range<int>& r) {
                      const std::size_t begin = static_cast<std::size_t>(r.begin()) * row_bytes;
                      const std::size_t end = static_cast<std::size_t>(r.end()) * row_bytes;
                      add_saturated(data + begin, noise + begin, end - begin);
                    });
}

void Renderer::render_background(int camera, std::uint64_t frame, cv::Mat& bgr) const {
  HULLCAP_CHECK(camera >= 0 && camera < rig_.size(), "camera {} out of range", camera);
  cams_[static_cast<std::size_t>(camera)].background.copyTo(bgr);
  add_noise(bgr, camera, frame, 1);
}

void Renderer::render(const Scene& scene, int camera, std::uint64_t frame,
                      const CameraTargets& out) const {
  HULLCAP_CHECK(camera >= 0 && camera < rig_.size(), "camera {} out of range", camera);
  HULLCAP_CHECK(out.bgr != nullptr, "render: no colour target");
  const Camera& cam = rig_.cameras[static_cast<std::size_t>(camera)];
  const CameraData& cd = cams_[static_cast<std::size_t>(camera)];
  cv::Mat& bgr = *out.bgr;
  cd.background.copyTo(bgr);
  if (out.silhouette) {
    out.silhouette->create(cam.height, cam.width, CV_8UC1);
    out.silhouette->setTo(0);
  }
  if (out.skin) {
    out.skin->create(cam.height, cam.width, CV_8UC1);
    out.skin->setTo(0);
  }
  shade_shadows(scene.shadow, camera, bgr);

  const Body& body = scene.body;
  const auto& prims = body.primitives;
  HULLCAP_CHECK(prims.size() <= 64, "render: at most 64 primitives, got {}", prims.size());
  std::vector<ScreenBox> boxes(prims.size());
  ScreenBox all{cam.width, cam.height, 0, 0};
  for (std::size_t i = 0; i < prims.size(); ++i) {
    boxes[i] = screen_box(cam, prims[i].box_min, prims[i].box_max);
    if (boxes[i].empty()) continue;
    all.x0 = std::min(all.x0, boxes[i].x0);
    all.y0 = std::min(all.y0, boxes[i].y0);
    all.x1 = std::max(all.x1, boxes[i].x1);
    all.y1 = std::max(all.y1, boxes[i].y1);
  }
  const Vector3d light = Vector3d(0.35, 0.25, 0.9).normalized();
  const Vector3d origin = cd.centre;
  if (!all.empty()) {
    tbb::parallel_for(
        tbb::blocked_range<int>(all.y0, all.y1, 4), [&](const tbb::blocked_range<int>& r) {
          std::array<int, 64> active{};
          for (int y = r.begin(); y < r.end(); ++y) {
            int n_active = 0;
            int x_begin = cam.width, x_end = 0;
            for (std::size_t i = 0; i < prims.size(); ++i) {
              const ScreenBox& b = boxes[i];
              if (b.empty() || y < b.y0 || y >= b.y1) continue;
              active[static_cast<std::size_t>(n_active++)] = static_cast<int>(i);
              x_begin = std::min(x_begin, b.x0);
              x_end = std::max(x_end, b.x1);
            }
            if (n_active == 0) continue;
            auto* row = bgr.ptr<cv::Vec3b>(y);
            unsigned char* sil = out.silhouette ? out.silhouette->ptr<unsigned char>(y) : nullptr;
            unsigned char* skin = out.skin ? out.skin->ptr<unsigned char>(y) : nullptr;
            const Eigen::Vector3f* rays = cd.rays.data() + static_cast<std::size_t>(y) * cam.width;
            for (int x = x_begin; x < x_end; ++x) {
              const Vector3d dir = rays[x].cast<double>();
              double best_t = INFINITY;
              int best = -1;
              for (int k = 0; k < n_active; ++k) {
                const int i = active[static_cast<std::size_t>(k)];
                const ScreenBox& b = boxes[static_cast<std::size_t>(i)];
                if (x < b.x0 || x >= b.x1) continue;
                const auto t = intersect(prims[static_cast<std::size_t>(i)], origin, dir);
                if (t && *t < best_t) {
                  best_t = *t;
                  best = i;
                }
              }
              if (best < 0) continue;
              const Vector3d p = origin + best_t * dir;
              const Vector3d n = surface_normal(prims[static_cast<std::size_t>(best)], p);
              const Material m = body.material_at(best, p);
              // Lambert under a key light plus a sky term brighter from above.
              const double shade = 0.78 + 0.14 * n.z() + 0.22 * std::max(0.0, n.dot(light));
              const Eigen::Vector3f& a = albedo_[static_cast<std::size_t>(m)];
              for (int ch = 0; ch < 3; ++ch) {
                const float v = a[2 - ch] * static_cast<float>(shade) * cd.gain_bgr[ch] * 255.0f;
                row[x][ch] = static_cast<unsigned char>(std::clamp(v + 0.5f, 0.0f, 255.0f));
              }
              if (sil) sil[x] = 255;
              if (skin && m == Material::kSkin) skin[x] = 255;
            }
          }
        });
  }
  add_noise(bgr, camera, frame, 0);
}

void Renderer::render_all(const Scene& scene, std::uint64_t frame,
                          std::span<const CameraTargets> out) const {
  HULLCAP_CHECK(static_cast<int>(out.size()) == rig_.size(),
                "render_all: {} targets for {} cameras", out.size(), rig_.size());
  tbb::parallel_for(0, rig_.size(),
                    [&](int c) { render(scene, c, frame, out[static_cast<std::size_t>(c)]); });
}

cv::Mat contact_sheet(std::span<const cv::Mat> images, int columns) {
  HULLCAP_CHECK(!images.empty(), "contact sheet of no images");
  const int n = static_cast<int>(images.size());
  if (columns <= 0) columns = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(n))));
  const int rows = (n + columns - 1) / columns;
  int cw = 0, ch = 0;
  for (const cv::Mat& m : images) {
    cw = std::max(cw, m.cols);
    ch = std::max(ch, m.rows);
  }
  cv::Mat sheet(rows * ch, columns * cw, CV_8UC3, cv::Scalar(32, 32, 32));
  for (int i = 0; i < n; ++i) {
    cv::Mat tile;
    const cv::Mat& m = images[static_cast<std::size_t>(i)];
    if (m.channels() == 1) {
      cv::cvtColor(m, tile, cv::COLOR_GRAY2BGR);
    } else {
      tile = m;
    }
    const cv::Rect where((i % columns) * cw, (i / columns) * ch, tile.cols, tile.rows);
    tile.copyTo(sheet(where));
    cv::putText(sheet, fmt::format("cam{}", i), where.tl() + cv::Point(8, 24),
                cv::FONT_HERSHEY_SIMPLEX, 0.7, cv::Scalar(0, 0, 0), 3, cv::LINE_AA);
    cv::putText(sheet, fmt::format("cam{}", i), where.tl() + cv::Point(8, 24),
                cv::FONT_HERSHEY_SIMPLEX, 0.7, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  }
  return sheet;
}

cv::Mat mask_overlay(const cv::Mat& bgr, const cv::Mat& silhouette, const cv::Mat& skin) {
  HULLCAP_CHECK(bgr.type() == CV_8UC3 && silhouette.type() == CV_8UC1 && skin.type() == CV_8UC1 &&
                    bgr.size() == silhouette.size() && bgr.size() == skin.size(),
                "mask_overlay: mismatched images");
  cv::Mat out = bgr * 0.3;
  bgr.copyTo(out, silhouette);
  out.setTo(cv::Scalar(255, 0, 255), skin);
  return out;
}

}  // namespace hullcap
