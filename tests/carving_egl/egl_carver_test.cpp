#include "actors/carving/egl/egl_carver.hpp"
#include "actors/carving/carver.hpp"
#include "actors/carving/edge_distance.hpp"
#include "actors/carving/gold_carver.hpp"
#include "actors/carving/synthetic.hpp"
#include "tests/carving/carve_backend_suite.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <cstdlib>
#include <future>
#include <iostream>
#include <random>

// The shared backend body runs for egl in test_carving; this binary only
// borrows its random rigs and masks.
namespace hullcap::testing {
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(CarveBackendTest);
}  // namespace hullcap::testing

namespace hullcap {
namespace {

// Why no EGL context can be made here (empty when one can). Tests skip only
// for that reason: a context that works but a carver that fails is a failure.
std::string egl_unavailable(gl::GlApi api = gl::GlApi::kAuto) {
  gl::EglContextOptions options;
  options.api = api;
  auto context = gl::EglContext::create(options);
  return context ? std::string() : context.error();
}

#define HULLCAP_SKIP_WITHOUT_EGL_API(api)                         \
  if (const std::string why = egl_unavailable(api); !why.empty()) \
  GTEST_SKIP() << "no EGL context for " << gl::to_string(api) << ": " << why
#define HULLCAP_SKIP_WITHOUT_EGL() HULLCAP_SKIP_WITHOUT_EGL_API(gl::GlApi::kAuto)

struct Scene {
  std::string name;
  Rig rig;
  std::vector<cv::Mat> masks;
  GridSpec grid;
};

Scene person_scene(const std::string& name, int n, int cameras, int width, int height,
                   double k1 = 0, double k2 = 0, double p1 = 0, double p2 = 0) {
  RingRigOptions o;
  o.cameras = cameras;
  o.width = width;
  o.height = height;
  o.k1 = k1;
  o.k2 = k2;
  o.p1 = p1;
  o.p2 = p2;
  Scene s{name, ring_rig(o), {}, GridSpec::default_volume(n)};
  s.masks = render_capsule_masks(s.rig, standing_person());
  return s;
}

// Random cameras around a non-cubic box, of differing image sizes, with
// distortion, seeing blobby random masks: many edges, so many voxel centres
// land near pixel boundaries.
Scene random_scene(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  Scene s;
  s.name = "random" + std::to_string(seed);
  s.grid = GridSpec::box({-0.9, -0.7, 0.1}, {0.8, 0.9, 2.0}, 48, 40, 56);
  const int cameras = 3 + static_cast<int>(seed % 3);
  for (int i = 0; i < cameras; ++i) {
    const double a = 2.0 * 3.14159265358979 * (i + 0.3 * uni(rng)) / cameras;
    const int width = i % 2 == 0 ? 320 : 400;
    const int height = i % 2 == 0 ? 240 : 300;
    Camera cam = look_at_camera({3.0 * std::cos(a), 3.0 * std::sin(a), 0.8 + 1.5 * uni(rng)},
                                {0.1 * uni(rng), 0.1 * uni(rng), 1.0}, width, height,
                                200.0 + 80.0 * uni(rng));
    cam.dist = {-0.25 * uni(rng), 0.08 * uni(rng), 2e-3 * (uni(rng) - 0.5), 2e-3 * (uni(rng) - 0.5),
                0.01 * uni(rng)};
    cam.name = "cam" + std::to_string(i);
    cv::Mat small(height / 8, width / 8, CV_8UC1);
    cv::RNG(seed * 7919U + static_cast<unsigned>(i)).fill(small, cv::RNG::UNIFORM, 0, 256);
    cv::Mat mask;
    cv::resize(small, mask, {width, height}, 0, 0, cv::INTER_LINEAR);
    cv::threshold(mask, mask, 100, 1, cv::THRESH_BINARY);  // values 0 / 1: any non-zero is in
    s.rig.cameras.push_back(cam);
    s.masks.push_back(mask);
  }
  return s;
}

struct Comparison {
  std::int64_t differences = 0;
  std::int64_t outside_tolerance = 0;
  double needed_px = 0.0;  // largest edge distance among differing voxels
  std::int64_t gold_count = 0;
};

// Every differing voxel must lie within kEglCarveTolerancePx of a mask edge
// in some camera; reports the largest such distance actually needed.
Comparison compare(const Scene& s, const Occupancy& gold, const Occupancy& egl) {
  Comparison c;
  c.gold_count = gold.count();
  for (std::size_t w = 0; w < gold.words().size(); ++w) {
    std::uint64_t diff = gold.words()[w] ^ egl.words()[w];
    while (diff != 0) {
      const auto i =
          static_cast<std::uint32_t>(w * 64 + static_cast<std::size_t>(std::countr_zero(diff)));
      diff &= diff - 1;
      ++c.differences;
      double nearest = 1.0;
      const Eigen::Vector3d centre = s.grid.centre(i);
      for (int k = 0; k < s.rig.size(); ++k) {
        const Camera& cam = s.rig.cameras[static_cast<std::size_t>(k)];
        const auto p = cam.project(centre);
        if (!p) continue;
        nearest =
            std::min(nearest, distance_to_mask_edge(s.masks[static_cast<std::size_t>(k)], *p, 1.0));
      }
      c.needed_px = std::max(c.needed_px, nearest);
      if (nearest >= kEglCarveTolerancePx) ++c.outside_tolerance;
    }
  }
  return c;
}

Expected<std::unique_ptr<Carver>> make_egl(const GridSpec& grid, EglCarveMethod method,
                                           gl::GlApi api = gl::GlApi::kAuto) {
  CarveOptions options;
  options.grid = grid;
  options.backend = CarveBackend::kEgl;
  EglCarverOptions egl;
  egl.method = method;
  egl.context.api = api;
  return create_egl_carver(options, egl);
}

Occupancy carve_gold(const Scene& s) {
  CarveOptions options;
  options.grid = s.grid;
  options.backend = CarveBackend::kGold;
  GoldCarver gold(options);
  Occupancy out;
  gold.carve(s.rig, s.masks, out);
  return out;
}

struct MethodCase {
  EglCarveMethod method;
  gl::GlApi api;
};

std::string case_name(const ::testing::TestParamInfo<MethodCase>& info) {
  return to_string(info.param.method) + "_" + gl::to_string(info.param.api);
}

class EglCarverMatchesGold : public ::testing::TestWithParam<MethodCase> {
 protected:
  void check_scene(const Scene& s, bool expect_nonempty = true) {
    HULLCAP_SKIP_WITHOUT_EGL_API(GetParam().api);
    auto carver = make_egl(s.grid, GetParam().method, GetParam().api);
    ASSERT_TRUE(carver.ok()) << carver.error();
    const Occupancy gold = carve_gold(s);
    Occupancy egl;
    (*carver)->carve(s.rig, s.masks, egl);
    ASSERT_EQ(egl.spec(), s.grid);
    const Comparison c = compare(s, gold, egl);
    std::cout << "[ EGL      ] " << s.name << " " << (*carver)->name() << ": gold " << c.gold_count
              << " voxels, " << c.differences << " differ, largest edge distance " << c.needed_px
              << " px (tolerance " << kEglCarveTolerancePx << ")\n";
    RecordProperty("differences", static_cast<int>(c.differences));
    if (expect_nonempty) {
      EXPECT_GT(c.gold_count, 0) << s.name;
    }
    EXPECT_EQ(c.outside_tolerance, 0) << s.name << ": " << c.differences << " voxels differ, up to "
                                      << c.needed_px << " px from an edge";
    // A second carve on the same carver (resources reused) gives the same.
    Occupancy again;
    (*carver)->carve(s.rig, s.masks, again);
    EXPECT_EQ(again, egl);
  }
};

TEST_P(EglCarverMatchesGold, Person64At320x240) {
  check_scene(person_scene("person64", 64, 4, 320, 240));
}

TEST_P(EglCarverMatchesGold, Person128At640x480) {
  check_scene(person_scene("person128", 128, 4, 640, 480));
}

TEST_P(EglCarverMatchesGold, Person128WithDistortion) {
  check_scene(person_scene("person128_dist", 128, 4, 640, 480, -0.22, 0.06, 1.5e-3, -8e-4));
}

TEST_P(EglCarverMatchesGold, Person64ThreeCamerasWithDistortion) {
  check_scene(person_scene("person64_3cam_dist", 64, 3, 320, 240, 0.12, -0.03, -1e-3, 1e-3));
}

TEST_P(EglCarverMatchesGold, RandomRigsAndMasks) {
  for (unsigned seed = 1; seed <= 4; ++seed) {
    check_scene(random_scene(seed));
    if (IsSkipped() || HasFailure()) return;
  }
}

TEST_P(EglCarverMatchesGold, SharedSuiteRandomRigsWithinTheStrictTolerance) {
  // The carving suite's random rigs (cameras inside and beside the box,
  // skew, strong distortion) and masks (ellipses plus salt noise), held to
  // kEglCarveTolerancePx rather than the suite's looser bound.
  std::mt19937 rng(99);
  std::uniform_int_distribution<int> dim(5, 45);
  std::uniform_int_distribution<int> cams(1, 5);
  for (int trial = 0; trial < 10; ++trial) {
    SCOPED_TRACE("trial " + std::to_string(trial));
    Scene s;
    s.name = "suite_random" + std::to_string(trial);
    s.grid = GridSpec::box({-0.3, -0.5, 0.1}, {0.4, 0.2, 0.9}, dim(rng), dim(rng), dim(rng));
    s.rig = testing::random_rig(s.grid, rng, cams(rng));
    s.masks = testing::random_masks(s.rig, rng);
    check_scene(s, /*expect_nonempty=*/false);
    if (IsSkipped() || HasFailure()) return;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Methods, EglCarverMatchesGold,
    ::testing::Values(MethodCase{EglCarveMethod::kBlend, gl::GlApi::kAuto},
                      MethodCase{EglCarveMethod::kSinglePass, gl::GlApi::kAuto},
                      MethodCase{EglCarveMethod::kCompute, gl::GlApi::kAuto},
                      MethodCase{EglCarveMethod::kSinglePass, gl::GlApi::kGles},
                      MethodCase{EglCarveMethod::kCompute, gl::GlApi::kGles}),
    case_name);

TEST(EglCarver, SlicesInSeveralPassesMatchOnePass) {
  // A small framebuffer limit forces several passes over the slices.
  const Scene s = person_scene("passes", 64, 4, 320, 240);
  CarveOptions options;
  options.grid = s.grid;
  EglCarverOptions small;
  small.method = EglCarveMethod::kSinglePass;
  small.max_framebuffer_size = 200;  // 3x3 tiles of 64^2 per pass -> 8 passes
  auto a = create_egl_carver(options, small);
  HULLCAP_SKIP_WITHOUT_EGL();
  ASSERT_TRUE(a.ok()) << a.error();
  EglCarverOptions big = small;
  big.max_framebuffer_size = 4096;
  auto b = create_egl_carver(options, big);
  ASSERT_TRUE(b.ok()) << b.error();
  Occupancy oa, ob;
  (*a)->carve(s.rig, s.masks, oa);
  (*b)->carve(s.rig, s.masks, ob);
  EXPECT_EQ(oa, ob);
  EXPECT_GT(oa.count(), 0);
}

TEST(EglCarver, FactoryGivesTheEglBackend) {
  CarveOptions options;
  options.grid = GridSpec::default_volume(32);
  options.backend = CarveBackend::kEgl;
  auto carver = Carver::create(options);
  HULLCAP_SKIP_WITHOUT_EGL();
  ASSERT_TRUE(carver.ok()) << carver.error();
  EXPECT_EQ((*carver)->name().rfind("egl", 0), 0U) << (*carver)->name();
}

TEST(EglCarver, UnavailableEglIsAnErrorValueAndCpuStillWorks) {
  CarveOptions options;
  options.grid = GridSpec::default_volume(32);
  EglCarverOptions egl;
  egl.context.platform = gl::EglPlatform::kDevice;
  egl.context.device = 4242;  // no such device
  auto carver = create_egl_carver(options, egl);
  ASSERT_FALSE(carver.ok());
  EXPECT_NE(carver.error().find("carving backend 'egl'"), std::string::npos) << carver.error();
  EXPECT_NE(carver.error().find("4242"), std::string::npos) << carver.error();
  // What a caller does with the error: fall back to the CPU backend.
  options.backend = CarveBackend::kCpu;
  auto cpu = Carver::create(options);
  ASSERT_TRUE(cpu.ok()) << cpu.error();
  const Scene s = person_scene("fallback", 32, 4, 160, 120);
  Occupancy out;
  (*cpu)->carve(s.rig, s.masks, out);
  EXPECT_GT(out.count(), 0);
}

TEST(EglCarver, BogusEglPlatformVariableDoesNotCrash) {
  // EGL_PLATFORM steers only eglGetDisplay(EGL_DEFAULT_DISPLAY), which we do
  // not use: creation either works or returns a message.
  const char* old = std::getenv("EGL_PLATFORM");
  const std::string saved = old != nullptr ? old : "";
  setenv("EGL_PLATFORM", "no-such-platform", 1);
  CarveOptions options;
  options.grid = GridSpec::default_volume(16);
  auto carver = create_egl_carver(options);
  if (old != nullptr) {
    setenv("EGL_PLATFORM", saved.c_str(), 1);
  } else {
    unsetenv("EGL_PLATFORM");
  }
  if (!carver) {
    EXPECT_FALSE(carver.error().empty());
  } else {
    EXPECT_FALSE((*carver)->name().empty());
  }
}

TEST(EglCarver, ComputeUnavailableIsReported) {
  // Asking for compute on a context without it is an error value; where
  // compute exists this simply succeeds.
  CarveOptions options;
  options.grid = GridSpec::default_volume(16);
  EglCarverOptions egl;
  egl.method = EglCarveMethod::kCompute;
  auto carver = create_egl_carver(options, egl);
  if (!carver) {
    EXPECT_NE(carver.error().find("compute"), std::string::npos) << carver.error();
  }
}

TEST(EglCarver, RejectsBadInputWithErrors) {
  const Scene s = person_scene("bad", 32, 4, 160, 120);
  CarveOptions options;
  options.grid = s.grid;
  auto carver = create_egl_carver(options);
  HULLCAP_SKIP_WITHOUT_EGL();
  ASSERT_TRUE(carver.ok()) << carver.error();
  Occupancy out;
  std::vector<cv::Mat> three(s.masks.begin(), s.masks.begin() + 3);
  EXPECT_THROW((*carver)->carve(s.rig, three, out), Error);
  std::vector<cv::Mat> wrong_size = s.masks;
  wrong_size[1] = cv::Mat::zeros(10, 10, CV_8UC1);
  EXPECT_THROW((*carver)->carve(s.rig, wrong_size, out), Error);
  // Still usable after an error.
  (*carver)->carve(s.rig, s.masks, out);
  EXPECT_GT(out.count(), 0);
}

TEST(EglCarver, CamerasThatMissTheBoxCarveEverything) {
  Scene s = person_scene("away", 32, 4, 160, 120);
  for (Camera& cam : s.rig.cameras) {
    cam = look_at_camera(cam.centre(), cam.centre() * 2.0, cam.width, cam.height, cam.K(0, 0));
  }
  for (cv::Mat& m : s.masks) m.setTo(255);
  for (EglCarveMethod method :
       {EglCarveMethod::kBlend, EglCarveMethod::kSinglePass, EglCarveMethod::kCompute}) {
    auto carver = make_egl(s.grid, method);
    HULLCAP_SKIP_WITHOUT_EGL();
    ASSERT_TRUE(carver.ok()) << carver.error();
    Occupancy out;
    (*carver)->carve(s.rig, s.masks, out);
    EXPECT_EQ(out.count(), 0) << to_string(method);
  }
}

TEST(EglCarver, CarveFromAnotherThreadIsAContractError) {
  const Scene s = person_scene("thread", 16, 4, 160, 120);
  CarveOptions options;
  options.grid = s.grid;
  auto carver = create_egl_carver(options);
  HULLCAP_SKIP_WITHOUT_EGL();
  ASSERT_TRUE(carver.ok()) << carver.error();
  auto other = std::async(std::launch::async, [&] {
    Occupancy out;
    try {
      (*carver)->carve(s.rig, s.masks, out);
    } catch (const ContractError&) {
      return true;
    }
    return false;
  });
  EXPECT_TRUE(other.get());
  Occupancy out;
  EXPECT_NO_THROW((*carver)->carve(s.rig, s.masks, out));
}

TEST(EglCarver, TwoCarversOnOneThreadKeepTheirOwnState) {
  const Scene a = person_scene("a", 32, 4, 160, 120);
  const Scene b = person_scene("b", 40, 3, 200, 150);
  auto ca = make_egl(a.grid, EglCarveMethod::kSinglePass);
  HULLCAP_SKIP_WITHOUT_EGL();
  ASSERT_TRUE(ca.ok()) << ca.error();
  auto cb = make_egl(b.grid, EglCarveMethod::kCompute);
  ASSERT_TRUE(cb.ok()) << cb.error();
  Occupancy oa1, ob1, oa2, ob2;
  (*ca)->carve(a.rig, a.masks, oa1);
  (*cb)->carve(b.rig, b.masks, ob1);
  (*ca)->carve(a.rig, a.masks, oa2);
  (*cb)->carve(b.rig, b.masks, ob2);
  EXPECT_EQ(oa1, oa2);
  EXPECT_EQ(ob1, ob2);
  EXPECT_EQ(oa1.spec(), a.grid);
  EXPECT_EQ(ob1.spec(), b.grid);
}

TEST(EglCarver, ParsesMethodNames) {
  EXPECT_EQ(parse_egl_carve_method("blend"), EglCarveMethod::kBlend);
  EXPECT_EQ(parse_egl_carve_method("compute"), EglCarveMethod::kCompute);
  EXPECT_THROW(parse_egl_carve_method("cuda"), Error);
  EglCarverOptions bad;
  bad.max_framebuffer_size = 3;
  EXPECT_THROW(bad.check(), Error);
}

}  // namespace
}  // namespace hullcap
