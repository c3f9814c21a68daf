#include "runtime/poses/poses_io.hpp"
#include "runtime/core/error.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <new>

namespace hullcap {
namespace {

PoseRecord sample_pose() {
  PoseRecord r;
  r.frame = 7;
  r.t = 7.0 / 30.0;
  r.state = TrackState::kTracking;
  r.has_joints = true;
  for (int j = 0; j < kNumJoints; ++j) {
    r.joints[static_cast<std::size_t>(j)] = {0.1 * j, -0.05 * j, 1.0 + 0.01 * j};
    r.tracked[static_cast<std::size_t>(j)] = j % 3 != 0;
  }
  return r;
}

// A record constructed over memory full of garbage (as a stack slot or a
// reused heap block can be) holds zero joints: `Joints15 joints{}` did not,
// since Eigen's vectors are not zeroed by value-initialisation, and a take
// written from a default truth record then held NaNs or garbage.
template <typename Record>
bool default_joints_are_zero() {
  alignas(Record) unsigned char buf[sizeof(Record)];
  std::memset(buf, 0xA5, sizeof(buf));
  Record* r = new (buf) Record;
  bool zero = true;
  for (const auto& p : r->joints) zero = zero && p.x() == 0 && p.y() == 0 && p.z() == 0;
  r->~Record();
  return zero;
}

TEST(PoseRecord, DefaultRecordsHoldZeroJoints) {
  EXPECT_TRUE(default_joints_are_zero<PoseRecord>());
  EXPECT_TRUE(default_joints_are_zero<TruthRecord>());
  EXPECT_TRUE(default_joints_are_zero<BodyPose>());
}

TEST(PoseRecord, RoundTripsThroughJsonLine) {
  const PoseRecord r = sample_pose();
  const std::string line = to_json_line(r);
  EXPECT_EQ(line.find('\n'), std::string::npos);
  EXPECT_EQ(line.rfind("{\"frame\":7,\"t\":", 0), 0U) << line;
  const PoseRecord back = parse_pose_line(line, "test");
  EXPECT_EQ(back.frame, 7);
  EXPECT_EQ(back.state, TrackState::kTracking);
  ASSERT_TRUE(back.has_joints);
  for (int j = 0; j < kNumJoints; ++j) {
    EXPECT_LT(
        (back.joints[static_cast<std::size_t>(j)] - r.joints[static_cast<std::size_t>(j)]).norm(),
        1e-6);
    EXPECT_EQ(back.tracked[static_cast<std::size_t>(j)], r.tracked[static_cast<std::size_t>(j)]);
  }
  EXPECT_EQ(to_json_line(back), line);  // deterministic
}

TEST(PoseRecord, NoEstimateWritesNullJoints) {
  PoseRecord r;
  r.frame = 0;
  const std::string line = to_json_line(r);
  EXPECT_NE(line.find("\"joints\":null"), std::string::npos) << line;
  EXPECT_NE(line.find("\"state\":\"init\""), std::string::npos) << line;
  EXPECT_FALSE(parse_pose_line(line, "x").has_joints);
}

TEST(PoseRecord, MalformedLinesNameWhereAndWhat) {
  auto expect_error = [](const std::string& line, const std::string& fragment) {
    try {
      (void)parse_pose_line(line, "poses.jsonl:3");
      ADD_FAILURE() << "no error for " << line;
    } catch (const Error& e) {
      const std::string msg = e.what();
      const auto at = msg.find("poses.jsonl:3");
      EXPECT_NE(at, std::string::npos) << msg;
      EXPECT_EQ(msg.find("poses.jsonl:3", at + 1), std::string::npos) << "named twice: " << msg;
      EXPECT_NE(msg.find(fragment), std::string::npos) << msg;
    }
  };
  expect_error("{\"frame\": 1", "not valid JSON");
  expect_error("[1,2]", "expected a JSON object");
  expect_error("{\"t\": 0, \"state\": \"init\", \"joints\": null}", "'frame'");
  // A truth line handed as poses: no state.
  expect_error("{\"frame\": 0, \"t\": 0, \"joints\": null}", "missing field 'state'");
  expect_error("{\"frame\": 0, \"t\": 0, \"state\": \"flying\", \"joints\": null}", "flying");
  expect_error("{\"frame\": 0, \"t\": 0, \"state\": \"init\", \"joints\": {\"neck\": [1,2,3]}}",
               "head_top");
  expect_error("{\"frame\": \"zero\", \"t\": 0, \"state\": \"init\", \"joints\": null}",
               "wrong type");
  // A number too large for a double is a JSON error too (found by fuzz_inputs).
  expect_error("{\"frame\": 0, \"t\": -0.1e84902, \"state\": \"init\", \"joints\": null}",
               "not valid JSON");
}

TEST(TruthRecord, ReadsFileAndReportsLine) {
  const auto file = std::filesystem::temp_directory_path() / "hullcap_truth_test.jsonl";
  TruthRecord t;
  t.frame = 0;
  for (auto& p : t.joints) p = {0.5, 0.25, 1.0};
  {
    std::ofstream f(file);
    f << to_json_line(t) << "\n";
    t.frame = 1;
    t.in_volume = false;
    f << to_json_line(t) << "\r\n\n";
    f << "{\"frame\": 2}\n";
  }
  try {
    (void)read_truth(file);
    FAIL() << "expected an error on line 4";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("hullcap_truth_test.jsonl:4"), std::string::npos)
        << e.what();
  }
  {
    std::ofstream f(file);
    t.frame = 0;
    f << to_json_line(t) << "\n";
  }
  const auto back = read_truth(file);
  ASSERT_EQ(back.size(), 1U);
  EXPECT_FALSE(back[0].in_volume);
  EXPECT_DOUBLE_EQ(back[0].joints[3].y(), 0.25);
  std::filesystem::remove(file);
}

}  // namespace
}  // namespace hullcap
