// Carving real photographs: the Middlebury dino and temple sparse rings, read
// from ../shared/data when present (skipped with a message when not).
#include "actors/carving/middlebury.hpp"
#include "actors/carving/carver.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <filesystem>
#include <fstream>
#include <set>

namespace hullcap {
namespace {

namespace fs = std::filesystem;

fs::path middlebury_dir() { return fs::path(HULLCAP_SHARED_DATA_DIR) / "middlebury_sparse_ring"; }

struct CarveResult {
  std::int64_t kept_in_box = 0;  // occupied voxels inside the published tight box
  std::int64_t box_voxels = 0;   // voxels of the grid inside that box
  std::int64_t occupied = 0;     // all occupied voxels
  std::int64_t outside_box = 0;  // occupied voxels outside the box grown by 3% + a voxel
  std::int64_t far_outside = 0;  // occupied voxels outside the box grown by 15%
  Eigen::Vector3d hull_min = Eigen::Vector3d::Constant(1e9);   // of occupied centres, metres
  Eigen::Vector3d hull_max = Eigen::Vector3d::Constant(-1e9);  // of occupied centres, metres
};

// Carves on a grid over the published box grown by 20% per side, so a hull
// spilling out of the box would show, and counts where the voxels lie.
CarveResult carve_set(const std::string& set, const std::string& prefix, const Eigen::Vector3d& lo,
                      const Eigen::Vector3d& hi, const std::set<std::string>& skip) {
  const fs::path dir = middlebury_dir() / set;
  const auto views = read_middlebury_par(dir / (prefix + "_par.txt"));
  EXPECT_EQ(views.size(), 16U);
  Rig rig;
  std::vector<cv::Mat> masks;
  for (const auto& v : views) {
    if (skip.count(v.image) != 0) continue;
    const cv::Mat img = cv::imread((dir / v.image).string(), cv::IMREAD_COLOR);
    if (img.empty()) throw Error("cannot read " + (dir / v.image).string());
    rig.cameras.push_back(v.camera);
    masks.push_back(black_background_silhouette(img));
  }
  const Eigen::Vector3d grow = 0.2 * (hi - lo);
  CarveOptions o;
  o.grid = GridSpec::box(lo - grow, hi + grow, 105, 105, 105);
  auto carver = std::move(Carver::create(o).value());
  Occupancy hull;
  carver->carve(rig, masks, hull);
  CarveResult r;
  // A visual hull from a ring of 16 views contains the object and exceeds it
  // where the ring constrains it least (under and beside the base), and the
  // recipe's silhouettes are 3 px wider than the object: hence the margins.
  const Eigen::Vector3d tol = 0.03 * (hi - lo) + o.grid.voxel_size();
  const Eigen::Vector3d far = 0.15 * (hi - lo);
  for (int z = 0; z < o.grid.nz; ++z) {
    for (int y = 0; y < o.grid.ny; ++y) {
      for (int x = 0; x < o.grid.nx; ++x) {
        const Eigen::Vector3d c = o.grid.centre(x, y, z);
        const bool in_box = (c.array() >= lo.array()).all() && (c.array() <= hi.array()).all();
        const bool in_tol =
            (c.array() >= (lo - tol).array()).all() && (c.array() <= (hi + tol).array()).all();
        r.box_voxels += in_box ? 1 : 0;
        if (!hull.get(x, y, z)) continue;
        r.hull_min = r.hull_min.cwiseMin(c);
        r.hull_max = r.hull_max.cwiseMax(c);
        r.kept_in_box += in_box ? 1 : 0;
        const bool in_far =
            (c.array() >= (lo - far).array()).all() && (c.array() <= (hi + far).array()).all();
        ++r.occupied;
        r.outside_box += in_tol ? 0 : 1;
        r.far_outside += in_far ? 0 : 1;
      }
    }
  }
  return r;
}

TEST(Middlebury, DinoHullLiesInsideItsPublishedBox) {
  if (!fs::exists(middlebury_dir())) GTEST_SKIP() << "no " << middlebury_dir() << " here";
  // dinoSR0006 is the one view not listed in dinoSR_good_silhouette_images.txt.
  const auto r = carve_set("dinoSparseRing", "dinoSR", {-0.061897, -0.018874, -0.057845},
                           {0.010897, 0.068227, 0.015495}, {"dinoSR0006.png"});
  const double kept = static_cast<double>(r.kept_in_box) / static_cast<double>(r.box_voxels);
  RecordProperty("kept_fraction", std::to_string(kept));
  std::printf("dino: %lld of %lld box voxels kept (%.1f %%), %lld of %lld outside the box + 3%%\n",
              static_cast<long long>(r.kept_in_box), static_cast<long long>(r.box_voxels),
              100.0 * kept, static_cast<long long>(r.outside_box),
              static_cast<long long>(r.occupied));
  std::printf("  hull spans (%.4f %.4f %.4f) .. (%.4f %.4f %.4f)\n", r.hull_min.x(), r.hull_min.y(),
              r.hull_min.z(), r.hull_max.x(), r.hull_max.y(), r.hull_max.z());
  EXPECT_EQ(r.far_outside, 0);
  EXPECT_LT(static_cast<double>(r.outside_box), 0.03 * static_cast<double>(r.occupied));
  EXPECT_GT(kept, 0.15);
  EXPECT_LT(kept, 0.45);
}

TEST(Middlebury, TempleHullLiesInsideItsPublishedBox) {
  if (!fs::exists(middlebury_dir())) GTEST_SKIP() << "no " << middlebury_dir() << " here";
  const auto r = carve_set("templeSparseRing", "templeSR", {-0.073568, 0.021728, -0.012445},
                           {0.028855, 0.181892, 0.062736}, {});
  const double kept = static_cast<double>(r.kept_in_box) / static_cast<double>(r.box_voxels);
  RecordProperty("kept_fraction", std::to_string(kept));
  std::printf(
      "temple: %lld of %lld box voxels kept (%.1f %%), %lld of %lld outside the box + 3%%\n",
      static_cast<long long>(r.kept_in_box), static_cast<long long>(r.box_voxels), 100.0 * kept,
      static_cast<long long>(r.outside_box), static_cast<long long>(r.occupied));
  std::printf("  hull spans (%.4f %.4f %.4f) .. (%.4f %.4f %.4f)\n", r.hull_min.x(), r.hull_min.y(),
              r.hull_min.z(), r.hull_max.x(), r.hull_max.y(), r.hull_max.z());
  EXPECT_EQ(r.far_outside, 0);
  EXPECT_LT(static_cast<double>(r.outside_box), 0.03 * static_cast<double>(r.occupied));
  EXPECT_GT(kept, 0.15);
  EXPECT_LT(kept, 0.45);
}

TEST(MiddleburyPar, MalformedLinesNameFileLineAndField) {
  const fs::path dir = fs::temp_directory_path() / "hullcap_middlebury_par_test";
  fs::create_directories(dir);
  const fs::path f = dir / "bad_par.txt";
  {
    std::ofstream out(f);
    out << "2\n";
    out << "a.png 100 0 50 0 100 40 0 0 1 1 0 0 0 1 0 0 0 1 0 0 1\n";
    out << "b.png 100 0 50 0 100 40 0 0 1 1 0 0 0 1 0 0 0 1 0 zero 1\n";
  }
  try {
    read_middlebury_par(f);
    ADD_FAILURE() << "expected an Error";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("bad_par.txt:3"), std::string::npos) << m;
    EXPECT_NE(m.find("t2"), std::string::npos) << m;
  }
  {
    std::ofstream out(f);
    out << "3\na.png 100 0 50 0 100 40 0 0 1 1 0 0 0 1 0 0 0 1 0 0 1\n";
  }
  EXPECT_THROW(read_middlebury_par(f), Error);
  {
    std::ofstream out(f);
    out << "1\na.png 100 0 50 0 100 40 0 0 1 2 0 0 0 1 0 0 0 1 0 0 1\n";  // not a rotation
  }
  EXPECT_THROW(read_middlebury_par(f), Error);
  {
    std::ofstream out(f);
    out << "1\na.png 100 0 50 0 100 40 0 0 1 1 0 0 0 1 0 0 0 1 0.5 0 1\n";
  }
  const auto views = read_middlebury_par(f);
  ASSERT_EQ(views.size(), 1U);
  EXPECT_EQ(views[0].image, "a.png");
  EXPECT_DOUBLE_EQ(views[0].camera.K(0, 2), 50.0);
  EXPECT_DOUBLE_EQ(views[0].camera.t.x(), 0.5);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace hullcap
