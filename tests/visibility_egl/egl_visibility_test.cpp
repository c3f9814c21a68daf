#include "actors/visibility/egl/egl_visibility.hpp"
#include "actors/carving/carver.hpp"
#include "actors/carving/synthetic.hpp"
#include "actors/visibility/visibility.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <future>
#include <iostream>
#include <iterator>

namespace hullcap {
namespace {

std::string egl_unavailable() {
  auto context = gl::EglContext::create();
  return context ? std::string() : context.error();
}

#define HULLCAP_SKIP_WITHOUT_EGL() \
  if (const std::string why = egl_unavailable(); !why.empty()) GTEST_SKIP() << "no EGL: " << why

double jaccard(const std::vector<std::uint32_t>& a, const std::vector<std::uint32_t>& b) {
  if (a.empty() && b.empty()) return 1.0;
  std::vector<std::uint32_t> both;
  std::set_intersection(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(both));
  return static_cast<double>(both.size()) / static_cast<double>(a.size() + b.size() - both.size());
}

struct Scene {
  Rig rig;
  std::vector<cv::Mat> silhouettes;
  std::vector<cv::Mat> skin;
  Occupancy hull;
};

// The standing person carved on the CPU; skin = head and hands.
Scene person(int n, int width, int height, double k1 = 0.0) {
  RingRigOptions o;
  o.width = width;
  o.height = height;
  o.k1 = k1;
  Scene s;
  s.rig = ring_rig(o);
  const std::vector<Capsule> body = standing_person();
  s.silhouettes = render_capsule_masks(s.rig, body);
  std::vector<Capsule> skin;
  for (const Capsule& c : body) {
    // Head (the big sphere at 1.6 m) and hands (the small capsules near 0.8 m).
    if (c.a.z() > 1.55 || (c.a.z() < 0.88 && c.a.z() > 0.78 && std::abs(c.a.x()) > 0.3)) {
      skin.push_back(c);
    }
  }
  s.skin = render_capsule_masks(s.rig, skin);
  CarveOptions co;
  co.grid = GridSpec::default_volume(n);
  co.backend = CarveBackend::kCpu;
  auto carver = Carver::create(co);
  (*carver)->carve(s.rig, s.silhouettes, s.hull);
  return s;
}

struct VisCase {
  int n;
  int width;
  int height;
  double k1;
  int downsample;
  double footprint;
};

class EglVisibilityMatchesCpu : public testing::TestWithParam<VisCase> {};

TEST_P(EglVisibilityMatchesCpu, SetsOverlap) {
  HULLCAP_SKIP_WITHOUT_EGL();
  const VisCase& p = GetParam();
  const Scene s = person(p.n, p.width, p.height, p.k1);
  VisibilityOptions options;
  options.downsample = p.downsample;
  options.footprint_scale = p.footprint;
  auto egl = create_egl_visibility(options);
  ASSERT_TRUE(egl.ok()) << egl.error();
  options.backend = VisibilityBackend::kCpu;
  auto cpu = Visibility::create(options);
  ASSERT_TRUE(cpu.ok()) << cpu.error();
  ReconstructionSets a, b;
  (*cpu)->compute(s.rig, s.hull, s.skin, a);
  (*egl)->compute(s.rig, s.hull, s.skin, b);
  EXPECT_FALSE(b.empty);
  EXPECT_EQ(a.surface, b.surface);
  EXPECT_EQ(b.hull, s.hull);
  ASSERT_EQ(b.seen_by.size(), s.rig.cameras.size());
  ASSERT_FALSE(a.skin.empty());
  const double jv = jaccard(a.visible, b.visible);
  const double js = jaccard(a.skin, b.skin);
  std::cout << "[ EGL      ] " << p.n << "^3 " << p.width << "x" << p.height << " ds "
            << p.downsample << ": visible " << a.visible.size() << " / " << b.visible.size()
            << " (Jaccard " << jv << "), skin " << a.skin.size() << " / " << b.skin.size()
            << " (Jaccard " << js << ")";
  EXPECT_GE(jv, kEglVisibilityMinJaccard);
  EXPECT_GE(js, kEglVisibilityMinJaccard);
  for (std::size_t c = 0; c < a.seen_by.size(); ++c) {
    const double j = jaccard(a.seen_by[c], b.seen_by[c]);
    std::cout << ", cam" << c << " " << j;
    EXPECT_GE(j, kEglVisibilityMinJaccard) << "camera " << c;
    EXPECT_TRUE(std::is_sorted(b.seen_by[c].begin(), b.seen_by[c].end()));
  }
  std::cout << "\n";
  EXPECT_TRUE(std::includes(b.visible.begin(), b.visible.end(), b.skin.begin(), b.skin.end()));
  EXPECT_TRUE(
      std::includes(b.surface.begin(), b.surface.end(), b.visible.begin(), b.visible.end()));
  // Reusing the instance gives the same answer.
  ReconstructionSets again;
  (*egl)->compute(s.rig, s.hull, s.skin, again);
  EXPECT_EQ(again.visible, b.visible);
  EXPECT_EQ(again.skin, b.skin);
}

INSTANTIATE_TEST_SUITE_P(Scenes, EglVisibilityMatchesCpu,
                         testing::Values(VisCase{64, 320, 240, 0.0, 1, 1.0},
                                         VisCase{128, 640, 480, 0.0, 2, 1.0},
                                         VisCase{128, 640, 480, -0.2, 2, 1.0},
                                         VisCase{128, 640, 480, 0.0, 1, 1.5},
                                         VisCase{96, 640, 480, 0.1, 3, 2.0}));

TEST(EglVisibility, SeesTheCameraFacingSide) {
  HULLCAP_SKIP_WITHOUT_EGL();
  const Scene s = person(64, 320, 240);
  auto egl = create_egl_visibility(VisibilityOptions{});
  ASSERT_TRUE(egl.ok()) << egl.error();
  ReconstructionSets out;
  (*egl)->compute(s.rig, s.hull, {}, out);
  EXPECT_TRUE(out.skin.empty());  // no skin masks: no skin voxels
  const GridSpec& g = s.hull.spec();
  for (std::size_t c = 0; c < out.seen_by.size(); ++c) {
    const Eigen::Vector3d eye = s.rig.cameras[c].centre();
    ASSERT_FALSE(out.seen_by[c].empty());
    // Voxels this camera sees are, on average, nearer to it than the surface as a whole.
    double seen = 0.0, all = 0.0;
    for (std::uint32_t i : out.seen_by[c]) seen += (g.centre(i) - eye).norm();
    for (std::uint32_t i : out.surface) all += (g.centre(i) - eye).norm();
    EXPECT_LT(seen / static_cast<double>(out.seen_by[c].size()),
              all / static_cast<double>(out.surface.size()))
        << "camera " << c;
    EXPECT_LT(out.seen_by[c].size(), out.surface.size());
  }
}

TEST(EglVisibility, EmptyHullIsAFlaggedEmptyResult) {
  HULLCAP_SKIP_WITHOUT_EGL();
  const Scene s = person(32, 160, 120);
  auto egl = create_egl_visibility(VisibilityOptions{});
  ASSERT_TRUE(egl.ok()) << egl.error();
  ReconstructionSets out;
  (*egl)->compute(s.rig, Occupancy(s.hull.spec()), s.skin, out);
  EXPECT_TRUE(out.empty);
  EXPECT_TRUE(out.visible.empty());
  EXPECT_TRUE(out.skin.empty());
  EXPECT_EQ(out.seen_by.size(), s.rig.cameras.size());
}

TEST(EglVisibility, BadSkinMasksAreErrors) {
  HULLCAP_SKIP_WITHOUT_EGL();
  const Scene s = person(32, 160, 120);
  auto egl = create_egl_visibility(VisibilityOptions{});
  ASSERT_TRUE(egl.ok()) << egl.error();
  ReconstructionSets out;
  std::vector<cv::Mat> two(s.skin.begin(), s.skin.begin() + 2);
  EXPECT_THROW((*egl)->compute(s.rig, s.hull, two, out), Error);
  std::vector<cv::Mat> wrong = s.skin;
  wrong[0] = cv::Mat::zeros(5, 5, CV_8UC1);
  EXPECT_THROW((*egl)->compute(s.rig, s.hull, wrong, out), Error);
  EXPECT_NO_THROW((*egl)->compute(s.rig, s.hull, s.skin, out));
}

TEST(EglVisibility, UnavailableEglIsAnErrorValue) {
  gl::EglContextOptions context;
  context.platform = gl::EglPlatform::kDevice;
  context.device = 777;
  auto egl = create_egl_visibility(VisibilityOptions{}, context);
  ASSERT_FALSE(egl.ok());
  EXPECT_NE(egl.error().find("visibility backend 'egl'"), std::string::npos) << egl.error();
  auto cpu = Visibility::create(VisibilityOptions{});
  EXPECT_TRUE(cpu.ok());
}

TEST(EglVisibility, FactoryGivesTheEglBackend) {
  HULLCAP_SKIP_WITHOUT_EGL();
  VisibilityOptions options;
  options.backend = VisibilityBackend::kEgl;
  auto v = Visibility::create(options);
  ASSERT_TRUE(v.ok()) << v.error();
  EXPECT_EQ((*v)->name(), "egl");
}

TEST(EglVisibility, ComputeFromAnotherThreadIsAContractError) {
  HULLCAP_SKIP_WITHOUT_EGL();
  const Scene s = person(32, 160, 120);
  auto egl = create_egl_visibility(VisibilityOptions{});
  ASSERT_TRUE(egl.ok()) << egl.error();
  auto other = std::async(std::launch::async, [&] {
    ReconstructionSets out;
    try {
      (*egl)->compute(s.rig, s.hull, s.skin, out);
    } catch (const ContractError&) {
      return true;
    }
    return false;
  });
  EXPECT_TRUE(other.get());
}

}  // namespace
}  // namespace hullcap
