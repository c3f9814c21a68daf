#include "runtime/geometry/camera.hpp"
#include "runtime/core/error.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace hullcap {
namespace {

Camera test_camera() {
  Camera c = look_at_camera({3.0, 0.5, 1.6}, {0, 0, 1.0}, 640, 480, 550.0);
  c.name = "cam0";
  c.dist = {-0.08, 0.02, 0.001, -0.0005, 0.0};
  return c;
}

TEST(Camera, LookAtPutsTargetAtPrincipalPoint) {
  const Camera c = look_at_camera({3.0, 0.5, 1.6}, {0, 0, 1.0}, 640, 480, 550.0);
  const auto p = c.project({0, 0, 1.0});
  ASSERT_TRUE(p.has_value());
  EXPECT_NEAR(p->x(), 319.5, 1e-9);
  EXPECT_NEAR(p->y(), 239.5, 1e-9);
  // World up is image up (y down).
  const auto above = c.project({0, 0, 1.5});
  ASSERT_TRUE(above.has_value());
  EXPECT_LT(above->y(), 239.5);
  EXPECT_NEAR(c.R.determinant(), 1.0, 1e-12);
}

TEST(Camera, RayInvertsProjectionWithDistortion) {
  const Camera c = test_camera();
  const Eigen::Vector3d w(0.3, -0.2, 1.4);
  const auto p = c.project(w);
  ASSERT_TRUE(p.has_value());
  const Eigen::Vector3d dir = c.ray(*p);
  const Eigen::Vector3d expect = (w - c.centre()).normalized();
  EXPECT_LT((dir - expect).norm(), 1e-9);
}

TEST(Camera, BehindCameraDoesNotProject) {
  const Camera c = test_camera();
  EXPECT_FALSE(c.project(c.centre() - 1.0 * c.R.row(2).transpose()).has_value());
}

TEST(Rig, RoundTripsThroughFileStorage) {
  Rig rig;
  rig.cameras.push_back(test_camera());
  Camera c2 = look_at_camera({-3.0, 0.0, 1.5}, {0, 0, 1.0}, 320, 240, 280.0);
  c2.name = "cam1";
  rig.cameras.push_back(c2);
  const auto file = std::filesystem::temp_directory_path() / "hullcap_rig_roundtrip.yaml";
  write_rig(rig, file);
  const Rig back = read_rig(file);
  ASSERT_EQ(back.size(), 2);
  for (int i = 0; i < 2; ++i) {
    const Camera& a = rig.cameras[static_cast<std::size_t>(i)];
    const Camera& b = back.cameras[static_cast<std::size_t>(i)];
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.width, b.width);
    EXPECT_EQ(a.height, b.height);
    EXPECT_TRUE(a.K.isApprox(b.K, 1e-12));
    EXPECT_TRUE(a.R.isApprox(b.R, 1e-12));
    EXPECT_TRUE(a.t.isApprox(b.t, 1e-12));
    for (int k = 0; k < 5; ++k)
      EXPECT_DOUBLE_EQ(a.dist[static_cast<std::size_t>(k)], b.dist[static_cast<std::size_t>(k)]);
  }
  std::filesystem::remove(file);
}

TEST(Rig, MalformedFileNamesFileAndField) {
  const auto file = std::filesystem::temp_directory_path() / "hullcap_rig_bad.yaml";
  {
    std::ofstream f(file);
    f << "%YAML:1.0\n---\ncameras:\n  - { name: cam0, width: 640, height: 480 }\n";
  }
  try {
    (void)read_rig(file);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("hullcap_rig_bad.yaml"), std::string::npos) << msg;
    EXPECT_NE(msg.find("'K'"), std::string::npos) << msg;
  }
  EXPECT_THROW((void)read_rig("/nonexistent/rig.yaml"), Error);
  std::filesystem::remove(file);
}

// Text a fuzzer or a careless editor could produce: each gives an Error naming
// the file, never a crash or an OpenCV exception.
TEST(Rig, MalformedTextIsAnErrorNamingTheFile) {
  const char* const kBad[] = {
      "",
      "not yaml at all {{{",
      "%YAML:1.0\n---\ncameras: 3\n",
      "%YAML:1.0\n---\ncameras:\n  - 7\n",
      "%YAML:1.0\n---\ncameras:\n  - { width: abc, height: 480 }\n",
      "%YAML:1.0\n---\ncameras:\n  - { width: 640, height: 480, K: [1, 2, 3] }\n",
      "%YAML:1.0\n---\ncameras:\n  - { width: 640, height: 480, K: !!opencv-matrix\n"
      "      { rows: 3, cols: 3, dt: d, data: [ 1, 0, 0 ] } }\n",
      "%YAML:1.0\n---\ncameras: []\n",
      // a matrix declaring 4e9 elements: refused before OpenCV allocates it
      "%YAML:1.0\n---\ncameras:\n  - { width: 640, height: 480, K: !!opencv-matrix\n"
      "      { rows: 65536, cols: 65536, dt: d, data: [ 1 ] } }\n",
  };
  for (const char* text : kBad) {
    try {
      (void)parse_rig(text, "bad/rig.yaml");
      ADD_FAILURE() << "expected an error for: " << text;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("bad/rig.yaml"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace hullcap
