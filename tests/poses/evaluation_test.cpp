#include "runtime/poses/evaluation.hpp"
#include "runtime/core/error.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>

namespace hullcap {
namespace {

std::vector<TruthRecord> make_truth(int n) {
  std::vector<TruthRecord> v(static_cast<std::size_t>(n));
  for (int f = 0; f < n; ++f) {
    v[static_cast<std::size_t>(f)].frame = f;
    v[static_cast<std::size_t>(f)].t = f / 10.0;
    for (int j = 0; j < kNumJoints; ++j)
      v[static_cast<std::size_t>(f)].joints[static_cast<std::size_t>(j)] = {0.0, 0.0, 0.1 * j};
  }
  return v;
}

std::vector<PoseRecord> poses_from(const std::vector<TruthRecord>& truth, double offset_m) {
  std::vector<PoseRecord> v;
  for (const auto& t : truth) {
    PoseRecord p;
    p.frame = t.frame;
    p.t = t.t;
    p.state = TrackState::kTracking;
    p.has_joints = true;
    p.joints = t.joints;
    for (auto& q : p.joints) q.x() += offset_m;
    p.tracked.fill(true);
    v.push_back(p);
  }
  return v;
}

TEST(Evaluate, ExactPosesScorePerfect) {
  const auto truth = make_truth(20);
  const EvalReport r = evaluate(truth, poses_from(truth, 0.0), {});
  EXPECT_EQ(r.frames, 20);
  EXPECT_DOUBLE_EQ(r.mpjpe_mm, 0.0);
  EXPECT_DOUBLE_EQ(r.pck100, 1.0);
  EXPECT_EQ(r.lost_frames, 0);
}

TEST(Evaluate, ConstantOffsetGivesThatError) {
  const auto truth = make_truth(10);
  const EvalReport r = evaluate(truth, poses_from(truth, 0.07), {});
  EXPECT_NEAR(r.mpjpe_mm, 70.0, 1e-9);
  EXPECT_DOUBLE_EQ(r.pck50, 0.0);
  EXPECT_DOUBLE_EQ(r.pck100, 1.0);
  EXPECT_NEAR(r.joints[5].mpjpe_mm, 70.0, 1e-9);
}

TEST(Evaluate, HeadingErrorIsTheTurnBetweenTheLeftRightLines) {
  // A body facing +x (its left on +y); the estimate turned 30 degrees about
  // the vertical on every frame but one, which is turned 90 degrees.
  auto truth = make_truth(10);
  for (auto& t : truth) {
    t.joints[idx(Joint::kShoulderL)] = {0, 0.2, 1.4};
    t.joints[idx(Joint::kShoulderR)] = {0, -0.2, 1.4};
    t.joints[idx(Joint::kHipL)] = {0, 0.1, 0.9};
    t.joints[idx(Joint::kHipR)] = {0, -0.1, 0.9};
  }
  auto poses = poses_from(truth, 0.0);
  for (std::size_t f = 0; f < poses.size(); ++f) {
    const double a = (f == 3 ? 90.0 : 30.0) * M_PI / 180.0;
    const Eigen::Matrix3d rz = Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    for (auto& q : poses[f].joints) q = rz * q;
  }
  const EvalReport r = evaluate(truth, poses, {});
  EXPECT_EQ(r.heading_frames, 10);
  EXPECT_NEAR(r.heading_median_deg, 30.0, 1e-6);
  EXPECT_NEAR(r.heading_p90_deg, 90.0, 1e-6);
  EXPECT_NE(format_table(r).find("heading error: median 30.0 deg"), std::string::npos);
  // A body lying with its left-right line vertical has no heading.
  for (auto& t : truth) {
    for (Joint k : {Joint::kShoulderL, Joint::kShoulderR, Joint::kHipL, Joint::kHipR}) {
      t.joints[idx(k)] = {0, 0, t.joints[idx(k)].y()};
    }
  }
  EXPECT_EQ(evaluate(truth, poses, {}).heading_frames, 0);
  EXPECT_DOUBLE_EQ(evaluate(truth, poses_from(truth, 0.0), {}).heading_median_deg, 0.0);
}

TEST(Evaluate, LostFramesAndLongestLoss) {
  const auto truth = make_truth(10);
  auto poses = poses_from(truth, 0.0);
  for (int f = 2; f < 6; ++f) {
    poses[static_cast<std::size_t>(f)].state = TrackState::kLost;
    poses[static_cast<std::size_t>(f)].tracked[idx(Joint::kHandL)] = false;
  }
  poses[0].state = TrackState::kInit;
  poses[0].has_joints = false;
  const EvalReport r = evaluate(truth, poses, {});
  EXPECT_EQ(r.lost_frames, 5);
  EXPECT_EQ(r.joints[idx(Joint::kHandL)].lost_frames, 5);
  EXPECT_NEAR(r.joints[idx(Joint::kHandL)].longest_lost_s, 0.4, 1e-9);
  EXPECT_NEAR(r.pck100, 0.9, 1e-9);  // frame 0 has no estimate: a miss for every joint
  EXPECT_NEAR(r.first_tracking_s, 0.1, 1e-12);
}

TEST(Evaluate, MismatchedLengthsNameBothFiles) {
  const auto truth = make_truth(5);
  auto poses = poses_from(truth, 0.0);
  poses.pop_back();
  try {
    (void)evaluate(truth, poses, {}, "t/truth.jsonl", "o/poses.jsonl");
    FAIL();
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("t/truth.jsonl"), std::string::npos);
    EXPECT_NE(m.find("o/poses.jsonl"), std::string::npos);
  }
}

TEST(Evaluate, OutOfVolumeAndSkippedFramesAreNotScored) {
  auto truth = make_truth(10);
  truth[9].in_volume = false;
  auto poses = poses_from(truth, 0.0);
  poses[9].joints[0].x() += 5.0;
  poses[0].joints[0].x() += 5.0;
  EvalOptions opt;
  opt.skip_frames = 1;
  const EvalReport r = evaluate(truth, poses, opt);
  EXPECT_EQ(r.frames, 8);
  EXPECT_DOUBLE_EQ(r.mpjpe_mm, 0.0);
}

}  // namespace
}  // namespace hullcap
