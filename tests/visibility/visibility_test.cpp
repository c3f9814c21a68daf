// Surface voxels, item-buffer visibility and skin voxels on synthetic hulls.
#include "actors/visibility/visibility.hpp"
#include "actors/carving/carver.hpp"
#include "actors/carving/synthetic.hpp"
#include "actors/visibility/cpu_visibility.hpp"
#include "tests/carving/random_scenes.hpp"
#include "tests/visibility/visibility_reference.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <string>
#include <tuple>
#include <utility>

namespace hullcap {
namespace {

using testing::surface_brute_force;

TEST(SurfaceVoxels, SolidBoxKeepsItsShell) {
  const GridSpec g = GridSpec::default_volume(20);
  Occupancy o(g);
  for (int z = 5; z < 15; ++z)
    for (int y = 5; y < 15; ++y)
      for (int x = 5; x < 15; ++x) o.set(x, y, z);
  EXPECT_EQ(surface_voxels(o).size(), 1000U - 512U);
}

TEST(SurfaceVoxels, MatchesBruteForceOnRandomGrids) {
  std::mt19937 rng(5);
  // Widths around and past one 64-bit word exercise the row packing.
  for (const auto& dims : {Eigen::Vector3i(7, 9, 5), Eigen::Vector3i(64, 3, 4),
                           Eigen::Vector3i(70, 6, 5), Eigen::Vector3i(130, 4, 3)}) {
    const GridSpec g = GridSpec::box({0, 0, 0}, {1, 1, 1}, dims.x(), dims.y(), dims.z());
    for (double p : {0.5, 0.9, 1.0}) {
      Occupancy o(g);
      std::bernoulli_distribution on(p);
      for (std::uint32_t i = 0; i < g.count(); ++i) o.set(i, on(rng));
      EXPECT_EQ(surface_voxels(o), surface_brute_force(o)) << dims.transpose() << " p " << p;
    }
  }
}

// A solid ball of radius r (metres) centred at c on grid g.
Occupancy ball(const GridSpec& g, const Eigen::Vector3d& c, double r) {
  Occupancy o(g);
  for (std::uint32_t i = 0; i < g.count(); ++i) {
    if ((g.centre(i) - c).norm() <= r) o.set(i);
  }
  return o;
}

std::unique_ptr<Visibility> cpu_visibility(int downsample = 2) {
  VisibilityOptions o;
  o.downsample = downsample;
  return std::move(Visibility::create(o).value());
}

TEST(Visibility, SphereIsSeenOnTheCameraFacingSide) {
  const GridSpec g = GridSpec::default_volume(64);
  const Eigen::Vector3d c(0, 0, 1.1);
  const double r = 0.5;
  const Occupancy hull = ball(g, c, r);
  Rig rig;
  rig.cameras.push_back(look_at_camera({3, 0, 1.1}, c, 640, 480, 500));
  rig.cameras.push_back(look_at_camera({0, -3, 1.1}, c, 640, 480, 500));
  ReconstructionSets sets;
  cpu_visibility()->compute(rig, hull, {}, sets);
  EXPECT_FALSE(sets.empty);
  EXPECT_EQ(sets.surface, surface_brute_force(hull));
  ASSERT_EQ(sets.seen_by.size(), 2U);
  const double vs = g.voxel_size().maxCoeff();
  for (int i = 0; i < 2; ++i) {
    const Eigen::Vector3d eye = rig.cameras[static_cast<std::size_t>(i)].centre();
    std::int64_t front = 0, front_seen = 0;
    for (std::uint32_t v : sets.surface) {
      const Eigen::Vector3d p = g.centre(v);
      const Eigen::Vector3d n = (p - c).normalized();
      const Eigen::Vector3d view = (eye - p).normalized();
      const bool seen = std::binary_search(sets.seen_by[static_cast<std::size_t>(i)].begin(),
                                           sets.seen_by[static_cast<std::size_t>(i)].end(), v);
      // Nothing on the far side is seen (up to a voxel of slack at the limb).
      if (seen) {
        EXPECT_GT((p - c).dot(view), -2 * vs) << "camera " << i;
      }
      // The outer layer of the shell faces the camera; the shell is up to two
      // voxels thick where the inner layer misses a diagonal neighbour.
      if (n.dot(view) > 0.5 && (p - c).norm() > r - 0.5 * vs) {
        ++front;
        front_seen += seen ? 1 : 0;
      }
    }
    std::printf("camera %d: %lld of %lld outer front voxels seen\n", i,
                static_cast<long long>(front_seen), static_cast<long long>(front));
    EXPECT_GT(front_seen, 0.9 * static_cast<double>(front)) << "camera " << i;
  }
  // visible is the union of the per-camera sets; both are sorted.
  std::vector<std::uint32_t> uni;
  std::set_union(sets.seen_by[0].begin(), sets.seen_by[0].end(), sets.seen_by[1].begin(),
                 sets.seen_by[1].end(), std::back_inserter(uni));
  EXPECT_EQ(sets.visible, uni);
  EXPECT_TRUE(std::is_sorted(sets.visible.begin(), sets.visible.end()));
  EXPECT_TRUE(sets.skin.empty());  // no skin masks given
}

TEST(Visibility, FullAndHalfResolutionItemBuffersAgree) {
  const GridSpec g = GridSpec::default_volume(64);
  const Occupancy hull = ball(g, {0.1, 0, 1.0}, 0.4);
  const Rig rig = ring_rig({});
  ReconstructionSets full, half;
  cpu_visibility(1)->compute(rig, hull, {}, full);
  cpu_visibility(2)->compute(rig, hull, {}, half);
  std::vector<std::uint32_t> inter;
  std::set_intersection(full.visible.begin(), full.visible.end(), half.visible.begin(),
                        half.visible.end(), std::back_inserter(inter));
  const double jaccard =
      static_cast<double>(inter.size()) /
      static_cast<double>(full.visible.size() + half.visible.size() - inter.size());
  std::printf("visible: %zu at full, %zu at half resolution, Jaccard %.3f\n", full.visible.size(),
              half.visible.size(), jaccard);
  EXPECT_GT(jaccard, 0.85);
}

TEST(Visibility, SkinVoxelsNeedSkinInEveryCameraThatSeesThem) {
  const GridSpec g = GridSpec::default_volume(48);
  const Eigen::Vector3d c(0, 0, 1.0);
  const Occupancy hull = ball(g, c, 0.4);
  Rig rig;
  rig.cameras.push_back(look_at_camera({3, 0, 1.0}, c, 320, 240, 250));
  rig.cameras.push_back(look_at_camera({-3, 0.5, 1.0}, c, 320, 240, 250));
  auto vis = cpu_visibility();
  const auto masks = [&](int v0, int v1) {
    return std::vector<cv::Mat>{cv::Mat(240, 320, CV_8UC1, cv::Scalar(v0)),
                                cv::Mat(240, 320, CV_8UC1, cv::Scalar(v1))};
  };
  ReconstructionSets sets;
  vis->compute(rig, hull, masks(255, 255), sets);
  EXPECT_EQ(sets.skin, sets.visible);
  vis->compute(rig, hull, masks(0, 0), sets);
  EXPECT_TRUE(sets.skin.empty());
  // Skin only in camera 0: exactly the voxels camera 1 does not see.
  vis->compute(rig, hull, masks(255, 0), sets);
  std::vector<std::uint32_t> want;
  std::set_difference(sets.visible.begin(), sets.visible.end(), sets.seen_by[1].begin(),
                      sets.seen_by[1].end(), std::back_inserter(want));
  EXPECT_FALSE(want.empty());
  EXPECT_EQ(sets.skin, want);
  // Skin on the upper half of the image of camera 0 only, everywhere in camera 1:
  // the skin voxels seen only by camera 0 lie on the upper part of the ball.
  auto m = masks(0, 255);
  m[0](cv::Range(0, 120), cv::Range::all()).setTo(255);
  vis->compute(rig, hull, m, sets);
  for (std::uint32_t v : sets.skin) {
    if (!std::binary_search(sets.seen_by[0].begin(), sets.seen_by[0].end(), v)) continue;
    EXPECT_GT(g.centre(v).z(), c.z() - 2 * g.voxel_size().z());
  }
  EXPECT_FALSE(sets.skin.empty());
}

TEST(Visibility, EmptyHullIsAFlaggedEmptyResult) {
  const GridSpec g = GridSpec::default_volume(32);
  ReconstructionSets sets;
  sets.visible = {1, 2, 3};
  cpu_visibility()->compute(ring_rig({}), Occupancy(g), {}, sets);
  EXPECT_TRUE(sets.empty);
  EXPECT_TRUE(sets.surface.empty());
  EXPECT_TRUE(sets.visible.empty());
  EXPECT_TRUE(sets.skin.empty());
  EXPECT_EQ(sets.grid, g);
}

TEST(Visibility, EmptySilhouettesGiveAnEmptyFlaggedResult) {
  const Rig rig = ring_rig({});
  std::vector<cv::Mat> masks;
  for (const Camera& cam : rig.cameras)
    masks.emplace_back(cam.height, cam.width, CV_8UC1, cv::Scalar(0));
  CarveOptions co;
  co.grid = GridSpec::default_volume(32);
  Occupancy hull;
  Carver::create(co).value()->carve(rig, masks, hull);
  ReconstructionSets sets;
  cpu_visibility()->compute(rig, hull, masks, sets);
  EXPECT_TRUE(sets.empty);
}

TEST(Visibility, SkinMaskMismatchIsAnError) {
  const GridSpec g = GridSpec::default_volume(16);
  const Rig rig = ring_rig({});
  ReconstructionSets sets;
  std::vector<cv::Mat> masks(2, cv::Mat(480, 640, CV_8UC1, cv::Scalar(0)));
  EXPECT_THROW(cpu_visibility()->compute(rig, Occupancy(g), masks, sets), Error);
  masks.assign(4, cv::Mat(10, 10, CV_8UC1, cv::Scalar(0)));
  EXPECT_THROW(cpu_visibility()->compute(rig, Occupancy(g), masks, sets), Error);
}

TEST(VisibilityOptions, BadFieldsAreNamed) {
  VisibilityOptions o;
  o.downsample = 0;
  try {
    o.check();
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("downsample"), std::string::npos);
  }
  o.downsample = 1;
  o.footprint_scale = 10;
  EXPECT_THROW(o.check(), Error);
  EXPECT_EQ(parse_visibility_backend("cpu"), VisibilityBackend::kCpu);
  EXPECT_THROW(parse_visibility_backend("gpu"), Error);
}

TEST(Visibility, StandingPersonHasSkinWhereTheSkinMasksSay) {
  const Rig rig = ring_rig({});
  const auto person = standing_person();
  const auto masks = render_capsule_masks(rig, person);
  // Skin = head and hands (capsules 2 and the hands).
  std::vector<Capsule> skin_parts = {person[2]};
  for (std::size_t i = 4; i < person.size(); ++i) {
    if (i % 6 == 0) skin_parts.push_back(person[i]);  // hands are every 6th from index 6
  }
  const auto skin = render_capsule_masks(rig, skin_parts);
  CarveOptions co;
  co.grid = GridSpec::default_volume(96);
  Occupancy hull;
  Carver::create(co).value()->carve(rig, masks, hull);
  ReconstructionSets sets;
  cpu_visibility()->compute(rig, hull, skin, sets);
  ASSERT_FALSE(sets.skin.empty());
  EXPECT_TRUE(
      std::includes(sets.visible.begin(), sets.visible.end(), sets.skin.begin(), sets.skin.end()));
  // The definition, checked with Camera::project: skin iff on skin in every
  // camera that sees the voxel. (Visual-hull ghosts near the hands count too:
  // they are in the hull and project onto skin wherever seen.)
  for (std::uint32_t v : sets.visible) {
    const Eigen::Vector3d p = co.grid.centre(v);
    bool all_skin = true;
    for (std::size_t c = 0; c < rig.cameras.size(); ++c) {
      if (!std::binary_search(sets.seen_by[c].begin(), sets.seen_by[c].end(), v)) continue;
      const auto px = rig.cameras[c].project(p);
      ASSERT_TRUE(px.has_value());
      const int u = static_cast<int>(std::floor(px->x() + 0.5));
      const int w = static_cast<int>(std::floor(px->y() + 0.5));
      const bool inside = u >= 0 && w >= 0 && u < skin[c].cols && w < skin[c].rows;
      all_skin = all_skin && inside && skin[c].at<std::uint8_t>(w, u) != 0;
    }
    EXPECT_EQ(std::binary_search(sets.skin.begin(), sets.skin.end(), v), all_skin) << p.transpose();
  }
  // Each skin part (head, both hands) has skin voxels on it.
  for (const Capsule& k : skin_parts) {
    int near = 0;
    for (std::uint32_t v : sets.skin) {
      const Eigen::Vector3d p = co.grid.centre(v);
      const Eigen::Vector3d e = k.b - k.a;
      const double t =
          e.squaredNorm() > 0 ? std::clamp((p - k.a).dot(e) / e.squaredNorm(), 0.0, 1.0) : 0.0;
      near += (p - (k.a + t * e)).norm() < k.radius + 2 * co.grid.voxel_size().maxCoeff() ? 1 : 0;
    }
    EXPECT_GT(near, 5) << "skin part at " << k.a.transpose();
  }
}

void expect_same_sets(const ReconstructionSets& got, const ReconstructionSets& want,
                      const std::string& what) {
  EXPECT_EQ(got.empty, want.empty) << what;
  EXPECT_TRUE(got.grid == want.grid) << what;
  EXPECT_TRUE(got.hull == want.hull) << what;
  EXPECT_EQ(got.surface, want.surface) << what;
  EXPECT_EQ(got.visible, want.visible) << what;
  EXPECT_EQ(got.skin, want.skin) << what;
  EXPECT_EQ(got.seen_by, want.seen_by) << what;
}

// Every kernel (portable, AVX2 where the CPU has it) x threads, each instance
// reused over the scenes (buffers kept between frames), against the plain
// reference: the same sets, element for element.
// Returns the reference's visible and skin voxels summed over the scenes.
std::pair<std::size_t, std::size_t> expect_every_kernel_matches_reference(
    const VisibilityOptions& base,
    const std::vector<std::tuple<Rig, Occupancy, std::vector<cv::Mat>>>& scenes,
    const std::string& what) {
  std::vector<ReconstructionSets> want;
  std::pair<std::size_t, std::size_t> counts{0, 0};
  for (const auto& [rig, hull, skin] : scenes) {
    want.push_back(testing::reference_visibility(base, rig, hull, skin));
    counts.first += want.back().visible.size();
    counts.second += want.back().skin.size();
  }
  for (const bool portable : {true, false}) {
    for (const int threads : {1, 2}) {
      VisibilityOptions o = base;
      o.threads = threads;
      CpuVisibility vis(o, portable);
      if (!portable && !vis.uses_avx2()) continue;  // the same kernel as portable
      ReconstructionSets got;
      for (std::size_t i = 0; i < scenes.size(); ++i) {
        const auto& [rig, hull, skin] = scenes[i];
        vis.compute(rig, hull, skin, got);
        expect_same_sets(
            got, want[i],
            fmt::format("{} scene {} {} threads {} downsample {} footprint {}", what, i,
                        portable ? "portable" : "avx2", threads, o.downsample, o.footprint_scale));
      }
    }
  }
  return counts;
}

TEST(CpuVisibility, StandingPersonMatchesTheReferenceOnEveryKernel) {
  const Rig rig = ring_rig({});
  const auto person = standing_person();
  const auto masks = render_capsule_masks(rig, person);
  const auto skin = render_capsule_masks(rig, {person[2]});
  std::vector<std::tuple<Rig, Occupancy, std::vector<cv::Mat>>> scenes;
  for (const int n : {64, 128}) {
    CarveOptions co;
    co.grid = GridSpec::default_volume(n);
    Occupancy hull;
    Carver::create(co).value()->carve(rig, masks, hull);
    scenes.emplace_back(rig, hull, skin);
    if (n == 64) scenes.emplace_back(rig, hull, std::vector<cv::Mat>{});  // no skin masks
  }
  for (const int ds : {1, 2, 3}) {
    VisibilityOptions o;
    o.downsample = ds;
    const auto [visible, skin_voxels] = expect_every_kernel_matches_reference(o, scenes, "person");
    EXPECT_GT(visible, 1000U);
    EXPECT_GT(skin_voxels, 100U);
  }
  VisibilityOptions wide;
  wide.footprint_scale = 3.7;  // footprints wider than 4 pixels at 64^3
  expect_every_kernel_matches_reference(wide, scenes, "person");
}

// Random rigs (lens distortion, skew, cameras inside or beside the box, so
// voxels behind a camera and footprints clipped by the image), random hulls
// on grids whose rows are and are not whole 64-bit words, random skin masks.
TEST(CpuVisibility, RandomRigsMatchTheReferenceOnEveryKernel) {
  std::mt19937 rng(2024);
  std::uniform_real_distribution<double> unit(0, 1);
  std::vector<std::tuple<Rig, Occupancy, std::vector<cv::Mat>>> scenes;
  for (const auto& dims : {Eigen::Vector3i(64, 40, 30), Eigen::Vector3i(70, 33, 41),
                           Eigen::Vector3i(128, 20, 24), Eigen::Vector3i(13, 64, 17)}) {
    const GridSpec g = GridSpec::box({-1, -1, 0}, {1, 1, 2}, dims.x(), dims.y(), dims.z());
    for (int trial = 0; trial < 3; ++trial) {
      Rig rig = testing::random_rig(g, rng, 2 + trial);
      if (trial == 0) {
        for (Camera& cam : rig.cameras) cam.dist = {0, 0, 0, 0, 0};
      }
      Occupancy hull(g);
      for (int b = 0; b < 4; ++b) {
        const Eigen::Vector3d c =
            g.min + (g.max - g.min).cwiseProduct(Eigen::Vector3d(unit(rng), unit(rng), unit(rng)));
        const double r = 0.1 + 0.5 * unit(rng);
        for (std::uint32_t i = 0; i < g.count(); ++i) {
          if ((g.centre(i) - c).norm() <= r) hull.set(i);
        }
      }
      std::bernoulli_distribution flip(0.02);
      for (std::uint32_t i = 0; i < g.count(); ++i) {
        if (flip(rng)) hull.set(i, !hull.get(i));
      }
      scenes.emplace_back(rig, hull, testing::random_masks(rig, rng));
    }
  }
  for (const int ds : {1, 2, 3, 8}) {
    for (const double scale : {0.5, 1.0, 4.0}) {
      VisibilityOptions o;
      o.downsample = ds;
      o.footprint_scale = scale;
      const auto [visible, skin] = expect_every_kernel_matches_reference(o, scenes, "random");
      std::printf("downsample %d footprint %.1f: %zu visible, %zu skin voxels\n", ds, scale,
                  visible, skin);
      EXPECT_GT(visible, 1000U);
      EXPECT_GT(skin, 100U);
    }
  }
}

}  // namespace
}  // namespace hullcap
