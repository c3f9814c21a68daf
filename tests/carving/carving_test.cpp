// Carving pieces other than the shared backend body: options and factory,
// the mask tile summary, edge distances, the coarse-to-fine cost.
#include "actors/carving/carver.hpp"
#include "actors/carving/cpu_carver.hpp"
#include "actors/carving/edge_distance.hpp"
#include "actors/carving/gold_carver.hpp"
#include "actors/carving/mask_tiles.hpp"
#include "actors/carving/synthetic.hpp"
#include "tests/carving/random_scenes.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <initializer_list>
#include <random>

namespace hullcap {
namespace {

TEST(CarveOptions, GridTooBigForMemoryIsAClearError) {
  CarveOptions o;
  o.grid = GridSpec::default_volume(4096);
  try {
    auto c = Carver::create(o);
    ADD_FAILURE() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("exceeds"), std::string::npos) << e.what();
  }
}

TEST(CarveOptions, BadFieldsAreNamed) {
  CarveOptions o;
  o.threads = -1;
  EXPECT_THROW(o.check(), Error);
  o.threads = 0;
  o.grid.nx = 0;
  EXPECT_THROW(o.check(), Error);
  o.grid = GridSpec::box({0, 0, 0}, {0, 1, 1}, 4, 4, 4);
  EXPECT_THROW(o.check(), Error);
}

TEST(CarveBackend, ParsesAndPrintsNames) {
  for (auto b : {CarveBackend::kGold, CarveBackend::kCpu, CarveBackend::kEgl}) {
    EXPECT_EQ(parse_carve_backend(to_string(b)), b);
  }
  EXPECT_THROW(parse_carve_backend("gpu"), Error);
}

TEST(CarveBackend, EglUnavailableIsAnErrorValueNotACrash) {
  CarveOptions o;
  o.grid = GridSpec::default_volume(8);
  o.backend = CarveBackend::kEgl;
  auto c = Carver::create(o);
#if defined(HULLCAP_HAVE_EGL)
  if (c.ok()) {
    EXPECT_EQ(c.value()->name().substr(0, 3), "egl");
  } else {
    EXPECT_FALSE(c.error().empty());
  }
#else
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.error().find("EGL"), std::string::npos) << c.error();
#endif
}

TEST(MaskTiles, ConservativeAgainstBruteForce) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 20; ++trial) {
    const int w = 1 + static_cast<int>(rng() % 90), h = 1 + static_cast<int>(rng() % 70);
    cv::Mat m(h, w, CV_8UC1, cv::Scalar(0));
    // Blocks of random state, so "all" and "none" rectangles exist.
    const int bs = 1 + static_cast<int>(rng() % 20);
    for (int v = 0; v < h; ++v) {
      for (int u = 0; u < w; ++u) {
        const unsigned cell = static_cast<unsigned>((u / bs) * 31 + (v / bs) * 17 + trial);
        m.at<std::uint8_t>(v, u) = (cell % 3 == 0) ? 0 : static_cast<std::uint8_t>(1 + cell % 200);
      }
    }
    MaskTiles t;
    t.build(m);
    for (int q = 0; q < 300; ++q) {
      int x0 = static_cast<int>(rng() % static_cast<unsigned>(w)),
          x1 = static_cast<int>(rng() % static_cast<unsigned>(w));
      int y0 = static_cast<int>(rng() % static_cast<unsigned>(h)),
          y1 = static_cast<int>(rng() % static_cast<unsigned>(h));
      if (x0 > x1) std::swap(x0, x1);
      if (y0 > y1) std::swap(y0, y1);
      const cv::Mat roi = m(cv::Range(y0, y1 + 1), cv::Range(x0, x1 + 1));
      const int nz = cv::countNonZero(roi);
      if (t.none(x0, y0, x1, y1)) {
        EXPECT_EQ(nz, 0);
      }
      if (t.all(x0, y0, x1, y1)) {
        EXPECT_EQ(nz, static_cast<int>(roi.total()));
      }
      // Tile-aligned rectangles are decided exactly.
      constexpr int kTile = 1 << MaskTiles::kTileShift;
      if (x0 % kTile == 0 && y0 % kTile == 0 && ((x1 + 1) % kTile == 0 || x1 == w - 1) &&
          ((y1 + 1) % kTile == 0 || y1 == h - 1)) {
        EXPECT_EQ(t.none(x0, y0, x1, y1), nz == 0);
        EXPECT_EQ(t.all(x0, y0, x1, y1), nz == static_cast<int>(roi.total()));
      }
    }
  }
}

TEST(MaskTiles, LargeRectanglesAreDecidedExactly) {
  // Tile bits have no count to overflow: whole images of any size decide.
  for (int value : {0, 255}) {
    const cv::Mat m(1024, 2050, CV_8UC1, cv::Scalar(value));
    MaskTiles t;
    t.build(m);
    EXPECT_EQ(t.none(0, 0, 2049, 1023), value == 0);
    EXPECT_EQ(t.all(0, 0, 2049, 1023), value != 0);
    EXPECT_EQ(t.none(100, 200, 1900, 1000), value == 0);
    EXPECT_EQ(t.all(100, 200, 1900, 1000), value != 0);
  }
  cv::Mat m(1024, 2050, CV_8UC1, cv::Scalar(255));
  m.at<std::uint8_t>(777, 1999) = 0;
  MaskTiles t;
  t.build(m);
  EXPECT_FALSE(t.all(0, 0, 2049, 1023));
  EXPECT_TRUE(t.all(0, 0, 1995, 1023));
  EXPECT_FALSE(t.none(0, 0, 2049, 1023));
}

// The kernels' pixel-exact rectangle test (columns of 32 pixels, 8 rows per
// AVX2 instruction) against a count, both kernels, rectangles of every
// width up to 32 and height up to kExactHeight, anywhere in the image
// (column boundaries, the last column and the last rows included).
TEST(MaskTiles, PixelExactRectanglesAgainstBruteForce) {
  std::mt19937 rng(17);
  for (int trial = 0; trial < 30; ++trial) {
    const int w = 1 + static_cast<int>(rng() % 150), h = 1 + static_cast<int>(rng() % 100);
    cv::Mat m(h, w, CV_8UC1);
    cv::randu(m, 0, 3);
    if (trial % 2 == 0) m.setTo(0, m == 1);
    // Some solid blocks, so both answers are true somewhere.
    cv::rectangle(m, cv::Rect(static_cast<int>(rng() % static_cast<unsigned>(w)), 0, 40, h),
                  cv::Scalar(trial % 3 == 0 ? 0 : 200), cv::FILLED);
    MaskTiles t;
    t.build(m);
    int nones = 0, alls = 0;
    for (int q = 0; q < 400; ++q) {
      const int x0 = static_cast<int>(rng() % static_cast<unsigned>(w));
      const int y0 = static_cast<int>(rng() % static_cast<unsigned>(h));
      const int x1 = std::min(w - 1, x0 + static_cast<int>(rng() % MaskTiles::kExactWidth));
      const int y1 = std::min(h - 1, y0 + static_cast<int>(rng() % MaskTiles::kExactHeight));
      const cv::Mat roi = m(cv::Range(y0, y1 + 1), cv::Range(x0, x1 + 1));
      const int nz = cv::countNonZero(roi);
      const std::pair<bool, bool> want{nz == 0, nz == static_cast<int>(roi.total())};
      nones += want.first ? 1 : 0;
      alls += want.second ? 1 : 0;
      ASSERT_EQ(t.exact(x0, y0, x1, y1, /*portable=*/true), want)
          << x0 << "," << y0 << " " << x1 << "," << y1;
      ASSERT_EQ(t.exact(x0, y0, x1, y1), want) << x0 << "," << y0 << " " << x1 << "," << y1;
    }
    EXPECT_GT(nones + alls, 0);
  }
}

TEST(MaskTiles, PortableAndSimdBuildsAgree) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 30; ++trial) {
    const int w = 1 + static_cast<int>(rng() % 300), h = 1 + static_cast<int>(rng() % 40);
    cv::Mat m(h, w, CV_8UC1);
    cv::randu(m, 0, 3);  // about a third zero
    if (trial % 3 == 0) m.setTo(0, m == 1);
    MaskTiles simd, portable;
    simd.build(m);
    portable.build(m, /*portable=*/true);
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        ASSERT_EQ(portable.pixel(x, y), m.at<std::uint8_t>(y, x) != 0) << x << "," << y;
        ASSERT_EQ(simd.pixel(x, y), portable.pixel(x, y)) << x << "," << y;
      }
    }
    for (int q = 0; q < 200; ++q) {
      int x0 = static_cast<int>(rng() % static_cast<unsigned>(w)),
          x1 = static_cast<int>(rng() % static_cast<unsigned>(w));
      int y0 = static_cast<int>(rng() % static_cast<unsigned>(h)),
          y1 = static_cast<int>(rng() % static_cast<unsigned>(h));
      if (x0 > x1) std::swap(x0, x1);
      if (y0 > y1) std::swap(y0, y1);
      ASSERT_EQ(simd.none(x0, y0, x1, y1), portable.none(x0, y0, x1, y1));
      ASSERT_EQ(simd.all(x0, y0, x1, y1), portable.all(x0, y0, x1, y1));
    }
  }
}

TEST(EdgeDistance, MeasuresToTheNearestMaskChange) {
  cv::Mat m(20, 30, CV_8UC1, cv::Scalar(0));
  m(cv::Range::all(), cv::Range(10, 30)).setTo(255);  // columns >= 10 are inside
  // The change lies at u = 9.5.
  EXPECT_NEAR(distance_to_mask_edge(m, {9.7, 10.0}, 3.0), 0.2, 1e-12);
  EXPECT_NEAR(distance_to_mask_edge(m, {8.0, 10.0}, 3.0), 1.5, 1e-12);
  EXPECT_NEAR(distance_to_mask_edge(m, {20.0, 10.0}, 3.0), 3.0, 1e-12);  // capped
  // The image border is a change for inside pixels: u = 29.5 is the edge.
  EXPECT_NEAR(distance_to_mask_edge(m, {29.1, 10.0}, 3.0), 0.4, 1e-12);
  // Far outside the image nothing can change.
  EXPECT_NEAR(distance_to_mask_edge(m, {-50.0, 10.0}, 3.0), 3.0, 1e-12);
}

TEST(EdgeDistance, NearEdgeMarksOnlyVoxelsNearSilhouetteBoundaries) {
  RingRigOptions ro;
  ro.width = 160;
  ro.height = 120;
  ro.cameras = 3;
  const Rig rig = ring_rig(ro);
  const auto masks = render_capsule_masks(rig, standing_person());
  const GridSpec g = GridSpec::default_volume(32);
  const Occupancy near = near_mask_edge(rig, masks, g, 0.25);
  EXPECT_GT(near.count(), 0);
  EXPECT_LT(near.count(), g.count() / 4);
  Occupancy a(g), b(g);
  b.set(near.indices().front());
  EXPECT_EQ(count_differences_outside(a, b, near), 0);
  Occupancy c(g);
  for (std::uint32_t i = 0; i < g.count(); ++i) {
    if (!near.get(i)) {
      c.set(i);
      break;
    }
  }
  EXPECT_EQ(count_differences_outside(a, c, near), 1);
}

TEST(CpuCarver, CostFollowsTheSurfaceNotTheVolume) {
  const Rig rig = ring_rig({});
  const auto masks = render_capsule_masks(rig, standing_person());
  CarveOptions o;
  o.grid = GridSpec::default_volume(128);
  CpuCarver carver(o);
  Occupancy out;
  carver.carve(rig, masks, out);
  const auto s = carver.last_stats();
  EXPECT_GT(out.count(), 0);
  // Voxel-camera tests at the leaves are a small fraction of voxels x cameras.
  EXPECT_LT(s.leaf_tests, o.grid.count() / 10) << "leaf tests " << s.leaf_tests;
  EXPECT_LT(s.exact_tests, s.leaf_tests / 100 + 10);
}

// Every kernel (portable, AVX2 where the CPU has it) at each thread count
// carves what gold carves.
void expect_every_kernel_matches_gold(const Rig& rig, const std::vector<cv::Mat>& masks,
                                      CarveOptions o, std::initializer_list<int> thread_counts) {
  std::vector<CpuKernel> kernels = {CpuKernel::kPortable};
  if (CpuCarver::avx2_available()) kernels.push_back(CpuKernel::kAvx2);
  Occupancy want;
  GoldCarver(o).carve(rig, masks, want);
  for (const CpuKernel k : kernels) {
    for (const int threads : thread_counts) {
      o.threads = threads;
      CpuCarver carver(o, k);
      Occupancy got;
      carver.carve(rig, masks, got);
      EXPECT_TRUE(got == want) << "kernel " << static_cast<int>(k) << " threads " << threads;
    }
  }
}

// Ten random boxes and rigs from seed: every kernel (portable, AVX2 where
// the CPU has it), on one thread and on the TBB arena, against gold. Some
// grids are a multiple of 64 wide (words owned by one work item), most not.
void expect_random_rigs_match_gold(unsigned seed, bool undistorted) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> dim(5, 70);
  std::uniform_int_distribution<int> cams(1, 5);
  for (int trial = 0; trial < 10; ++trial) {
    SCOPED_TRACE("trial " + std::to_string(trial));
    const int nx = trial % 3 == 0 ? 64 : dim(rng);
    const GridSpec grid = GridSpec::box({-0.3, -0.5, 0.1}, {0.4, 0.2, 0.9}, nx, dim(rng), dim(rng));
    Rig rig = testing::random_rig(grid, rng, cams(rng));
    if (undistorted) {
      for (Camera& cam : rig.cameras) cam.dist = {0, 0, 0, 0, 0};
    }
    const auto masks = testing::random_masks(rig, rng);
    CarveOptions o;
    o.grid = grid;
    expect_every_kernel_matches_gold(rig, masks, o, {0, 1, 2});
  }
}

// Random rigs with distortion and skew.
TEST(CpuCarver, EveryKernelAndThreadingMatchesGold) { expect_random_rigs_match_gold(99, false); }

// Voxel centres that project exactly onto pixel-rounding boundaries (u + 0.5
// an integer) in a camera looking straight down the z axis: the fast
// arithmetic cannot decide them, gold's arithmetic must, and the result is
// still gold's.
TEST(CpuCarver, CentresOnRoundingBoundariesFallBackToGoldArithmetic) {
  Camera cam;
  cam.name = "axis";
  cam.width = 96;
  cam.height = 80;
  // Voxels of 1/32 m at depth 2 m with f = 64 px: 1 px per voxel. Centres
  // x = (2i - 31) / 64 m (exact in binary) give u = i - 15.5 + cx, so with
  // cx = 47 every u + 0.5 is an integer: a rounding boundary (same for v).
  cam.K << 64.0, 0.0, 47.0, 0.0, 64.0, 39.0, 0.0, 0.0, 1.0;
  cam.t = Eigen::Vector3d(0, 0, 2.0);
  Rig rig;
  rig.cameras.push_back(cam);
  const GridSpec grid = GridSpec::box({-0.5, -0.5, -1.0 / 64}, {0.5, 0.5, 1.0 / 64}, 32, 32, 1);
  std::mt19937 rng(5);
  const auto masks = testing::random_masks(rig, rng);
  CarveOptions o;
  o.grid = grid;
  Occupancy want;
  GoldCarver(o).carve(rig, masks, want);
  std::vector<CpuKernel> kernels = {CpuKernel::kPortable};
  if (CpuCarver::avx2_available()) kernels.push_back(CpuKernel::kAvx2);
  for (const CpuKernel k : kernels) {
    CpuCarver carver(o, k);
    Occupancy got;
    carver.carve(rig, masks, got);
    EXPECT_TRUE(got == want) << "kernel " << static_cast<int>(k);
    EXPECT_GT(carver.last_stats().exact_tests, 0) << "kernel " << static_cast<int>(k);
  }
}

// The AVX2 kernel's float32 leaf path runs for undistorted cameras: random
// rigs without distortion (cameras far off, and close enough to the box that
// the float bound is too loose and the double path takes over).
TEST(CpuCarver, UndistortedRigsMatchGold) { expect_random_rigs_match_gold(123, true); }

// Whole cubic nodes of undistorted cameras take their own node bound
// (corner offsets per voxel of side, one register for the bound and the
// pixel range): grids whose sides are powers of two, so every node is a
// whole cube, on random undistorted rigs and masks, and the bench's ring rig
// and person, against gold.
TEST(CpuCarver, WholeCubicNodesMatchGold) {
  std::mt19937 rng(77);
  for (int trial = 0; trial < 6; ++trial) {
    SCOPED_TRACE("trial " + std::to_string(trial));
    const int n = trial < 4 ? 64 : 128;
    const GridSpec grid = GridSpec::box({-0.3, -0.5, 0.1}, {0.4, 0.2, 0.9}, n, n, n);
    Rig rig = trial % 2 == 0 ? testing::random_rig(grid, rng, 4) : ring_rig({});
    for (Camera& cam : rig.cameras) cam.dist = {0, 0, 0, 0, 0};
    const auto masks = trial % 2 == 0 ? testing::random_masks(rig, rng)
                                      : render_capsule_masks(rig, standing_person());
    CarveOptions o;
    o.grid = trial % 2 == 0 ? grid : GridSpec::default_volume(n);
    expect_every_kernel_matches_gold(rig, masks, o, {1, 2});
  }
}

// Work items on the TBB arena: runs of octree roots along x that cover
// whole occupancy words (nx a multiple of 64; roots narrower than, as wide
// as and wider than a word, and a grid narrower than its roots) or single
// roots (words OR-ed atomically), against gold.
TEST(CpuCarver, WorkItemsOfEveryShapeMatchGold) {
  std::mt19937 rng(41);
  const int shapes[][3] = {
      {128, 40, 36}, {192, 48, 40}, {256, 24, 20}, {64, 300, 8}, {100, 90, 30}};
  for (const auto& n : shapes) {
    SCOPED_TRACE("grid " + std::to_string(n[0]) + "x" + std::to_string(n[1]) + "x" +
                 std::to_string(n[2]));
    const GridSpec grid = GridSpec::box({-0.3, -0.5, 0.1}, {0.4, 0.2, 0.9}, n[0], n[1], n[2]);
    const Rig rig = testing::random_rig(grid, rng, 3);
    const auto masks = testing::random_masks(rig, rng);
    CarveOptions o;
    o.grid = grid;
    expect_every_kernel_matches_gold(rig, masks, o, {1, 2, 4});
  }
}

// Centres projecting a small distance d from a rounding boundary (the
// camera of the test above with the principal point moved by d, and scaled
// so that its arithmetic is not exact in binary: f = 67.2 px at 2.1 m is
// still 1 px per voxel): beyond the double path's 1e-7 px, but within the
// float32 path's error bound for the smaller d, so the AVX2 kernel must send
// them to gold's arithmetic, and the result is gold's for every d on both
// kernels.
TEST(CpuCarver, CentresNearRoundingBoundariesMatchGoldOnTheFloatPath) {
  const GridSpec grid = GridSpec::box({-0.5, -0.5, -1.0 / 64}, {0.5, 0.5, 1.0 / 64}, 32, 32, 1);
  std::vector<CpuKernel> kernels = {CpuKernel::kPortable};
  if (CpuCarver::avx2_available()) kernels.push_back(CpuKernel::kAvx2);
  for (const double scale : {1.0, 1.05})
    for (const double d : {0.0, 1e-6, -1e-6, 1e-5, -1e-5, 1e-4, -1e-4, 4e-4, -4e-4, 3e-3, -3e-3}) {
      SCOPED_TRACE("scale " + std::to_string(scale) + " d " + std::to_string(d));
      Camera cam;
      cam.name = "axis";
      cam.width = 96;
      cam.height = 80;
      cam.K << 64.0 * scale, 0.0, 47.0 + d, 0.0, 64.0 * scale, 39.0 - d, 0.0, 0.0, 1.0;
      cam.t = Eigen::Vector3d(0, 0, 2.0 * scale);
      Rig rig;
      rig.cameras.push_back(cam);
      // A checkerboard: a centre rounded to the wrong pixel flips its voxel.
      cv::Mat board(cam.height, cam.width, CV_8UC1);
      for (int v = 0; v < board.rows; ++v) {
        for (int u = 0; u < board.cols; ++u)
          board.at<std::uint8_t>(v, u) = (u + v) % 2 == 0 ? 255 : 0;
      }
      const std::vector<cv::Mat> masks = {board};
      CarveOptions o;
      o.grid = grid;
      Occupancy want;
      GoldCarver(o).carve(rig, masks, want);
      for (const CpuKernel k : kernels) {
        CpuCarver carver(o, k);
        Occupancy got;
        carver.carve(rig, masks, got);
        EXPECT_TRUE(got == want) << "kernel " << static_cast<int>(k);
        if (k == CpuKernel::kAvx2 && std::abs(d) <= 1e-5) {
          EXPECT_GT(carver.last_stats().exact_tests, 0) << "the float path must doubt these";
        }
      }
    }
}

// An occupancy reused frame after frame: the second result is the second
// frame's alone, on every kernel and threading.
TEST(CpuCarver, ReusedOccupancyHoldsOnlyTheLatestFrame) {
  std::vector<CpuKernel> kernels = {CpuKernel::kPortable};
  if (CpuCarver::avx2_available()) kernels.push_back(CpuKernel::kAvx2);
  std::mt19937 rng(31);
  for (const int nx : {64, 128, 50}) {
    SCOPED_TRACE("nx " + std::to_string(nx));
    const GridSpec grid = GridSpec::box({-0.3, -0.5, 0.1}, {0.4, 0.2, 0.9}, nx, 40, 36);
    const Rig rig = testing::random_rig(grid, rng, 3);
    const auto first = testing::random_masks(rig, rng);
    const auto second = testing::random_masks(rig, rng);
    CarveOptions o;
    o.grid = grid;
    Occupancy want_first, want;
    GoldCarver(o).carve(rig, first, want_first);
    GoldCarver(o).carve(rig, second, want);
    ASSERT_FALSE(want_first == want);
    for (const CpuKernel k : kernels) {
      for (const int threads : {0, 1, 2}) {
        o.threads = threads;
        CpuCarver carver(o, k);
        Occupancy got;
        carver.carve(rig, first, got);
        EXPECT_TRUE(got == want_first)
            << "kernel " << static_cast<int>(k) << " threads " << threads;
        carver.carve(rig, second, got);
        EXPECT_TRUE(got == want) << "kernel " << static_cast<int>(k) << " threads " << threads;
      }
    }
  }
}

TEST(CpuCarver, Avx2RequestedWithoutAvx2IsAnError) {
  if (CpuCarver::avx2_available()) {
    CarveOptions o;
    o.grid = GridSpec::default_volume(8);
    EXPECT_EQ(CpuCarver(o).kernel(), CpuKernel::kAvx2);
    GTEST_SKIP() << "this CPU has AVX2";
  }
  CarveOptions o;
  EXPECT_THROW(CpuCarver(o, CpuKernel::kAvx2), Error);
}

}  // namespace
}  // namespace hullcap
