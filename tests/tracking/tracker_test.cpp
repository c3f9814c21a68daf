#include "actors/tracking/tracker.hpp"
#include "actors/tracking/synthetic_body.hpp"
#include "actors/tracking/tracker_options.hpp"

#include "runtime/core/error.hpp"

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <iterator>
#include <numbers>
#include <string_view>

namespace hullcap {
namespace {

constexpr double kPi = std::numbers::pi;

struct Frame {
  SyntheticSets sets;
  TrackerInput input(const GridSpec& g, int frame) const {
    return TrackerInput{g, &sets.hull, sets.surface, sets.skin, frame, {}};
  }
};

double joint_error(const PoseResult& r, const BodyPose& truth, int k) {
  return (r.joints[static_cast<std::size_t>(k)] - truth.joints[static_cast<std::size_t>(k)]).norm();
}

// Knee and foot estimates of one frame off by more than 10 cm (0-4).
int legs_off(const PoseResult& r, const BodyPose& truth) {
  int n = 0;
  for (Joint k : {Joint::kFootL, Joint::kFootR, Joint::kKneeL, Joint::kKneeR}) {
    n += joint_error(r, truth, idx(k)) > 0.1 ? 1 : 0;
  }
  return n;
}

double mean_error(const PoseResult& r, const BodyPose& truth) {
  double s = 0;
  for (int k = 0; k < kNumJoints; ++k) s += joint_error(r, truth, k);
  return s / kNumJoints;
}

std::string describe(const PoseResult& r, const BodyPose& truth) {
  std::string s = fmt::format("state={} reason='{}' hands={} |", to_string(r.state), r.reason,
                              to_string(r.hands));
  for (int k = 0; k < kNumJoints; ++k) {
    s += fmt::format(" {}={:.0f}", kJointNames[static_cast<std::size_t>(k)],
                     1000 * joint_error(r, truth, k));
  }
  if (std::getenv("HULLCAP_TRACK_DEBUG") != nullptr) {
    for (int k = 0; k < kNumJoints; ++k) {
      const auto& e = r.joints[static_cast<std::size_t>(k)];
      const auto& t = truth.joints[static_cast<std::size_t>(k)];
      s += fmt::format("\n  {:10s} est ({:+.3f} {:+.3f} {:+.3f}) truth ({:+.3f} {:+.3f} {:+.3f})",
                       kJointNames[static_cast<std::size_t>(k)], e.x(), e.y(), e.z(), t.x(), t.y(),
                       t.z());
    }
  }
  return s;
}

// Runs the tracker over a scripted motion; returns per-frame results.
template <typename Script>
std::vector<PoseResult> run(Tracker& tracker, const GridSpec& g, int frames, Script script,
                            std::vector<BodyPose>* truths = nullptr,
                            const VoxeliseOptions& vox = {}) {
  std::vector<PoseResult> out;
  Frame f;
  for (int i = 0; i < frames; ++i) {
    const BodyPose pose = puppet_pose(script(i));
    voxelise_body(pose, g, f.sets, vox);
    out.push_back(tracker.update(f.input(g, i)));
    if (truths != nullptr) truths->push_back(pose);
  }
  return out;
}

class TrackerGrid : public ::testing::TestWithParam<int> {};

TEST_P(TrackerGrid, InitialisesAllJointsOnAStandingPose) {
  const GridSpec g = GridSpec::default_volume(GetParam());
  Tracker tracker;
  Frame f;
  const BodyPose pose = puppet_pose({});
  voxelise_body(pose, g, f.sets);
  const PoseResult r = tracker.update(f.input(g, 0));
  ASSERT_EQ(r.state, TrackState::kTracking) << describe(r, pose);
  EXPECT_TRUE(r.has_joints);
  const double tol = GetParam() >= 128 ? 0.05 : 0.07;
  for (int k = 0; k < kNumJoints; ++k) {
    EXPECT_LT(joint_error(r, pose, k), tol)
        << kJointNames[static_cast<std::size_t>(k)] << " " << describe(r, pose);
    EXPECT_TRUE(r.tracked[static_cast<std::size_t>(k)]);
  }
  EXPECT_NEAR(r.body.stature, 1.75, 0.03);
  EXPECT_EQ(r.hands, HandsCase::kTwoDistinct);
}

INSTANTIATE_TEST_SUITE_P(Resolutions, TrackerGrid, ::testing::Values(64, 128));

}  // namespace
}  // namespace hullcap

namespace hullcap {
namespace {

struct Summary {
  double mean_mm = 0;
  double max_mm = 0;
  int tracking = 0;
  int frames = 0;
};

Summary summarise(const std::vector<PoseResult>& rs, const std::vector<BodyPose>& truth,
                  int skip = 0) {
  Summary s;
  int n = 0;
  for (std::size_t i = static_cast<std::size_t>(skip); i < rs.size(); ++i) {
    ++s.frames;
    if (rs[i].state != TrackState::kTracking) continue;
    ++s.tracking;
    for (int k = 0; k < kNumJoints; ++k) {
      const double e = 1000 * joint_error(rs[i], truth[i], k);
      s.mean_mm += e;
      s.max_mm = std::max(s.max_mm, e);
      ++n;
    }
  }
  if (n > 0) s.mean_mm /= n;
  return s;
}

void print_worst(const std::vector<PoseResult>& rs, const std::vector<BodyPose>& truth) {
  if (std::getenv("HULLCAP_TRACK_DEBUG") == nullptr) return;
  for (std::size_t i = 0; i<rs.size(); i += rs.size()> 40 ? 10 : 3) {
    std::printf("frame %zu %s\n", i, describe(rs[i], truth[i]).c_str());
  }
}

TEST(Tracker, StaysOnAStillPose) {
  const GridSpec g = GridSpec::default_volume(128);
  Tracker tracker;
  std::vector<BodyPose> truth;
  const auto rs = run(
      tracker, g, 10, [](int) { return PuppetParams{}; }, &truth);
  print_worst(rs, truth);
  const Summary s = summarise(rs, truth);
  EXPECT_EQ(s.tracking, 10);
  EXPECT_LT(s.mean_mm, 45);
}

// Linear blend of a parameter from a to b over [i0, i1] frames.
double ramp(int i, int i0, int i1, double a, double b) {
  const double t = std::clamp(static_cast<double>(i - i0) / std::max(1, i1 - i0), 0.0, 1.0);
  return a + (b - a) * t;
}

bool sides_kept(const PoseResult& r, const BodyPose& truth) {
  // Each left joint is nearer its own truth than the right one's.
  const std::array<std::array<Joint, 2>, 6> pairs = {{{Joint::kShoulderL, Joint::kShoulderR},
                                                      {Joint::kElbowL, Joint::kElbowR},
                                                      {Joint::kHandL, Joint::kHandR},
                                                      {Joint::kHipL, Joint::kHipR},
                                                      {Joint::kKneeL, Joint::kKneeR},
                                                      {Joint::kFootL, Joint::kFootR}}};
  for (const auto& [l, rr] : pairs) {
    const auto& el = r.joints[static_cast<std::size_t>(idx(l))];
    const auto& er = r.joints[static_cast<std::size_t>(idx(rr))];
    const auto& tl = truth.joints[static_cast<std::size_t>(idx(l))];
    const auto& tr = truth.joints[static_cast<std::size_t>(idx(rr))];
    if ((el - tl).norm() + (er - tr).norm() > (el - tr).norm() + (er - tl).norm() + 1e-9) {
      return false;
    }
  }
  return true;
}

void expect_tracked_well(const std::vector<PoseResult>& rs, const std::vector<BodyPose>& truth,
                         double mean_mm, double max_mm) {
  print_worst(rs, truth);
  const Summary s = summarise(rs, truth);
  std::printf("  %d/%d frames tracking, mean %.1f mm, max %.1f mm\n", s.tracking, s.frames,
              s.mean_mm, s.max_mm);
  EXPECT_EQ(s.tracking, s.frames);
  EXPECT_LT(s.mean_mm, mean_mm);
  EXPECT_LT(s.max_mm, max_mm);
  for (std::size_t i = 0; i < rs.size(); ++i) {
    EXPECT_TRUE(sides_kept(rs[i], truth[i])) << "frame " << i << " " << describe(rs[i], truth[i]);
  }
}

// The puppet's hips lie 0.023 h above the crotch it shows (the studio's
// bodies 0.03-0.05 L, the tracker's default 0.07 L, tuned on them), so its
// legs measured from the hips' prior come out 9 cm long. Tests of something
// else than the legs' length keep the fixed leg ratios, which are the
// puppet's own (MeasuresTheLegLengthFromTheHipsToTheSoles covers that).
TrackerOptions fixed_legs() {
  TrackerOptions o;
  o.leg_length_quantile = 0;
  return o;
}

// Likewise the puppet's shoulders lie 0.10 h below its neck joint, the
// studio's bodies' 0.085 L (the tracker's default prior, tuned on them).
// With the prior 2.6 cm above the puppet's shoulders the two tests of the
// elbows on raised and bent arms miss their bounds; they use the puppet's
// own shoulders. Its joints also lie deeper below the hull's top than the
// studio bodies' (0.03 h against the default shoulder_top_ratio 0.015 L), so
// the measured drop would move them 2.6 cm up again: not measured here
// (MeasuresTheShouldersDrop covers the measurement).
TrackerOptions puppet_shoulders(TrackerOptions o = {}) {
  o.shoulder_drop_ratio = 0.10;
  o.measure_shoulder_drop = false;
  return o;
}

TEST(Tracker, FollowsArmsRaisingSideways) {
  const GridSpec g = GridSpec::default_volume(128);
  Tracker tracker(fixed_legs());
  std::vector<BodyPose> truth;
  const auto rs = run(
      tracker, g, 40,
      [](int i) {
        PuppetParams p;
        p.arm_abduction = {ramp(i, 5, 35, 0.2, 1.5), ramp(i, 5, 35, 0.2, 1.3)};
        p.elbow_flexion = {ramp(i, 5, 35, 0.3, 0.1), 0.3};
        return p;
      },
      &truth);
  expect_tracked_well(rs, truth, 25, 60);
}

TEST(Tracker, FindsTheElbowsOfArmsRaisedBeforeTheBodyWithTheShouldersForward) {
  // Arms raised before the chest with the forearms bent up, the shoulders
  // come forward of the torso's depth (the puppet's 0.06 h, 10 cm; mb/05_02's
  // right shoulder lies 7 cm ahead of the prior with its hand at its face):
  // the elbow circles about the shoulder prior then run behind the hull's
  // arms. Circles about the prior moved along D_b2f
  // (elbow_shoulder_shift_ratio) find them: 16 mm against 98.
  const GridSpec g = GridSpec::default_volume(128);
  const auto script = [](int i) {
    PuppetParams p;
    if (i < 35) return p;  // standing while the body is measured
    const double t = std::min(1.0, (i - 35) / 10.0);
    p.shoulder_forward = 0.06 * t;
    p.arm_flexion = {0.9 * t, 0.9 * t};
    p.arm_abduction = {0.2 + 0.2 * t, 0.2 + 0.2 * t};
    p.elbow_flexion = {0.3 + 1.0 * t, 0.3 + 1.0 * t};
    return p;
  };
  const auto elbows = [&](double shift) {
    TrackerOptions o;
    o.elbow_shoulder_shift_ratio = shift;
    Tracker tracker(o);
    std::vector<BodyPose> truth;
    const auto rs = run(tracker, g, 60, script, &truth);
    double sum = 0;
    int n = 0;
    for (std::size_t i = 45; i < rs.size(); ++i) {
      EXPECT_EQ(rs[i].state, TrackState::kTracking) << describe(rs[i], truth[i]);
      for (Joint k : {Joint::kElbowL, Joint::kElbowR}) {
        sum += joint_error(rs[i], truth[i], idx(k));
        ++n;
      }
    }
    return sum / std::max(n, 1);
  };
  const double with = elbows(TrackerOptions{}.elbow_shoulder_shift_ratio);
  const double without = elbows(0);
  std::printf("  elbows %.0f mm (%.0f mm on the prior's circles only)\n", with * 1e3,
              without * 1e3);
  EXPECT_LT(with, without - 0.01);
}

TEST(Tracker, KeepsArmsCrossedBeforeTheChestOnTheirSides) {
  // Straight arms crossed before the chest put each hand 0.29 m (0.17 L)
  // across the midline on the other's side (daz/05_14 frames 100-107: its
  // hands were swapped back by cross_ratio 0.14, now off by default). The
  // hands keep their arms.
  const GridSpec g = GridSpec::default_volume(128);
  const auto script = [](int i) {
    PuppetParams p;
    if (i < 35) return p;  // standing while the body is measured
    const double t = std::min(1.0, (i - 35) / 12.0);
    p.arm_flexion = {1.2 * t, 1.2 * t};
    p.arm_abduction = {0.2 - 1.4 * t, 0.2 - 1.4 * t};
    p.elbow_flexion = {0.3 - 0.15 * t, 0.3 - 0.15 * t};
    return p;
  };
  Tracker tracker;
  std::vector<BodyPose> truth;
  const auto rs = run(tracker, g, 60, script, &truth);
  const auto across = [](const BodyPose& b, Joint hand) {
    return b.joints[static_cast<std::size_t>(idx(hand))].y() -
           b.joints[static_cast<std::size_t>(idx(Joint::kNeck))].y();
  };
  std::printf("  hands across the midline at the end: left %+.2f m, right %+.2f m\n",
              across(truth.back(), Joint::kHandL), across(truth.back(), Joint::kHandR));
  EXPECT_LT(across(truth.back(), Joint::kHandL), -0.25);  // the left hand on the right
  EXPECT_GT(across(truth.back(), Joint::kHandR), 0.25);
  for (std::size_t i = 35; i < rs.size(); ++i) {
    ASSERT_EQ(rs[i].state, TrackState::kTracking)
        << "frame " << i << " " << describe(rs[i], truth[i]);
    for (Joint k : {Joint::kHandL, Joint::kHandR}) {
      EXPECT_LT(joint_error(rs[i], truth[i], idx(k)), 0.05)
          << "frame " << i << " " << describe(rs[i], truth[i]);
    }
  }
  // The old rule swaps them back once both lie beyond 0.14 L.
  TrackerOptions swap_back;
  swap_back.cross_ratio = 0.14;
  Tracker old(swap_back);
  const auto rs_old = run(old, g, 60, script);
  int swapped = 0;
  for (std::size_t i = 35; i < rs_old.size(); ++i)
    swapped += sides_kept(rs_old[i], truth[i]) ? 0 : 1;
  EXPECT_GT(swapped, 5);
}

TEST(Tracker, KeepsFastCrossingHandsOnTheirSides) {
  // Arms crossing before the chest in 3 frames, the left hand passing
  // above the right (the hands about 20 cm a frame; daz/05_14's move 10 cm a
  // frame on frames 104-107): on the frame they pass, each lies nearer the
  // other's previous position. Compared with the previous hands moved on
  // by half their last motion (hand_prediction), they keep their sides.
  const GridSpec g = GridSpec::default_volume(128);
  const auto script = [](int i) {
    PuppetParams p;
    if (i < 35) return p;  // standing while the body is measured
    const double a = std::min(1.0, (i - 35) / 6.0);
    const double t = std::clamp((i - 41) / 3.0, 0.0, 1.0);
    p.arm_flexion = {1.2 * a + 0.35 * a, 1.2 * a};
    p.arm_abduction = {0.2 - 0.1 * a - 1.1 * t, 0.2 - 0.1 * a - 1.1 * t};
    p.elbow_flexion = {0.15, 0.15};
    return p;
  };
  const auto go = [&](double prediction) {
    TrackerOptions o;
    o.hand_prediction = prediction;
    Tracker tracker(o);
    std::vector<BodyPose> truth;
    const auto rs = run(tracker, g, 55, script, &truth);
    int off = 0;
    for (std::size_t i = 35; i < rs.size(); ++i) {
      EXPECT_EQ(rs[i].state, TrackState::kTracking) << i << " " << rs[i].reason;
      for (Joint k : {Joint::kHandL, Joint::kHandR}) {
        off += joint_error(rs[i], truth[i], idx(k)) > 0.1 ? 1 : 0;
      }
    }
    return off;
  };
  const int with = go(TrackerOptions{}.hand_prediction);
  const int without = go(0);
  // Without it both hands swap on the frame they pass (22 cm off each);
  // the reach test swaps them back on the next.
  EXPECT_EQ(with, 0);
  EXPECT_GE(without, 2);
  std::fprintf(stderr,
               "fast crossing hands: %d of 40 hand estimates off by > 10 cm with "
               "hand_prediction, %d without\n",
               with, without);
}

TEST(Tracker, KeepsClappingHandsOnTheirSides) {
  // Fast claps: the hands meet (one blob, joined) on every third frame and
  // part again to their own sides. The joined hands' motion from two hands
  // is their meeting, which hand_prediction does not move on (it would
  // cross them; on this puppet the reach test would swap them back).
  const GridSpec g = GridSpec::default_volume(128);
  const auto script = [](int i) {
    PuppetParams p;
    if (i < 35) return p;  // standing while the body is measured
    const double a = std::min(1.0, (i - 35) / 6.0);
    const int phase = i >= 41 ? (i - 41) % 3 : 0;
    const double in = phase == 0 ? -0.05 : phase == 1 ? -0.3 : -0.42;
    p.arm_flexion = {1.1 * a, 1.1 * a};
    p.arm_abduction = {0.2 + (in - 0.2) * a, 0.2 + (in - 0.2) * a};
    p.elbow_flexion = {0.2, 0.2};
    return p;
  };
  Tracker tracker(puppet_shoulders());
  std::vector<BodyPose> truth;
  const auto rs = run(tracker, g, 60, script, &truth);
  int joined = 0;
  for (std::size_t i = 35; i < rs.size(); ++i) {
    ASSERT_EQ(rs[i].state, TrackState::kTracking) << i << " " << rs[i].reason;
    joined += rs[i].hands == HandsCase::kJoined ? 1 : 0;
    EXPECT_TRUE(sides_kept(rs[i], truth[i])) << i << " " << describe(rs[i], truth[i]);
  }
  EXPECT_GE(joined, 4);
}

TEST(Tracker, FollowsArmsRaisingForwardAboveTheHead) {
  const GridSpec g = GridSpec::default_volume(128);
  Tracker tracker(puppet_shoulders(fixed_legs()));
  std::vector<BodyPose> truth;
  const auto rs = run(
      tracker, g, 40,
      [](int i) {
        PuppetParams p;
        p.arm_flexion = {ramp(i, 5, 35, 0.0, 2.6), ramp(i, 5, 35, 0.0, 1.2)};
        return p;
      },
      &truth);
  expect_tracked_well(rs, truth, 25, 70);
}

TEST(Tracker, FollowsWalkingSteps) {
  const GridSpec g = GridSpec::default_volume(128);
  Tracker tracker(fixed_legs());
  std::vector<BodyPose> truth;
  const auto rs = run(
      tracker, g, 60,
      [](int i) {
        PuppetParams p;
        const double ph = 2 * kPi * std::max(0, i - 5) / 30.0;  // one stride per second
        p.position = {-0.4 + 0.8 * std::max(0, i - 5) / 55.0, 0.0};
        p.hip_flexion = {0.35 * std::sin(ph), -0.35 * std::sin(ph)};
        p.knee_flexion = {0.4 * std::max(0.0, -std::sin(ph)), 0.4 * std::max(0.0, std::sin(ph))};
        p.arm_flexion = {-0.3 * std::sin(ph), 0.3 * std::sin(ph)};
        return p;
      },
      &truth);
  expect_tracked_well(rs, truth, 35, 120);
}

TEST(Tracker, FollowsJoinedHands) {
  const GridSpec g = GridSpec::default_volume(128);
  Tracker tracker(puppet_shoulders());
  std::vector<BodyPose> truth;
  const auto rs = run(
      tracker, g, 40,
      [](int i) {
        PuppetParams p;
        p.arm_flexion = {ramp(i, 5, 25, 0.0, 1.1), ramp(i, 5, 25, 0.0, 1.1)};
        p.arm_abduction = {ramp(i, 5, 25, 0.2, -0.42), ramp(i, 5, 25, 0.2, -0.42)};
        p.elbow_flexion = {ramp(i, 5, 25, 0.3, 0.2), ramp(i, 5, 25, 0.3, 0.2)};
        return p;
      },
      &truth);
  bool joined = false;
  for (const auto& r : rs) joined = joined || r.hands == HandsCase::kJoined;
  EXPECT_TRUE(joined);
  expect_tracked_well(rs, truth, 30, 100);
}

// The left arm rises sideways while the right hand is gloved for a third of
// a second (frames 10-19); with face_piece, a separate piece of skin lies
// inside the head meanwhile (as a face split by visibility leaves).
// face_piece: 2 x 2 x 2 skin voxels at piece from the neck joint while the
// right hand is hidden (by default behind the head's centre, apart from the face).
std::vector<PoseResult> run_hidden_hand(const TrackerOptions& o, bool face_piece,
                                        std::vector<BodyPose>& truth,
                                        const Eigen::Vector3d& piece = {-0.05, 0, 0.05}) {
  const GridSpec g = GridSpec::default_volume(128);
  Tracker tracker(o);
  std::vector<PoseResult> rs;
  Frame f;
  for (int i = 0; i < 40; ++i) {
    PuppetParams p;
    p.arm_abduction = {ramp(i, 5, 35, 0.2, 0.9), 0.2};
    VoxeliseOptions vox;
    const bool hidden = i >= 10 && i < 20;
    vox.skin_hand_r = !hidden;
    const BodyPose pose = puppet_pose(p);
    voxelise_body(pose, g, f.sets, vox);
    if (face_piece && hidden) {
      const Eigen::Vector3d c = pose.joints[static_cast<std::size_t>(idx(Joint::kNeck))] + piece;
      Eigen::Vector3i v;
      EXPECT_TRUE(g.locate(c, &v));
      for (int k = 0; k < 8; ++k) {
        f.sets.skin.push_back(g.index(v.x() + (k & 1), v.y() + ((k >> 1) & 1), v.z() + (k >> 2)));
      }
      std::sort(f.sets.skin.begin(), f.sets.skin.end());
      f.sets.skin.erase(std::unique(f.sets.skin.begin(), f.sets.skin.end()), f.sets.skin.end());
    }
    rs.push_back(tracker.update(f.input(g, i)));
    truth.push_back(pose);
  }
  return rs;
}

TEST(Tracker, KeepsAHiddenHandAndFindsItAgain) {
  std::vector<BodyPose> truth;
  const auto rs = run_hidden_hand(puppet_shoulders(fixed_legs()), false, truth);
  EXPECT_EQ(rs[15].hands, HandsCase::kOne);
  EXPECT_TRUE(rs[15].tracked[static_cast<std::size_t>(idx(Joint::kHandR))]);
  EXPECT_EQ(rs[30].hands, HandsCase::kTwoDistinct);
  expect_tracked_well(rs, truth, 25, 70);
}

// The puppet walks forward 2.5 cm a frame (0.75 m/s) and turns 0.3 rad while
// its right hand is gloved (no skin) over frames 10-24; the hidden hand's
// error over those frames, the largest and the last.
std::pair<double, double> hidden_hand_walking(const TrackerOptions& o) {
  const GridSpec g = GridSpec::default_volume(128);
  Tracker tracker(o);
  Frame f;
  double worst = 0;
  double last = 0;
  for (int i = 0; i < 30; ++i) {
    PuppetParams p;
    p.position = {-0.35 + 0.025 * i, 0};
    p.yaw = ramp(i, 10, 25, 0.0, 0.3);
    p.arm_abduction = {0.3, 0.3};
    VoxeliseOptions vox;
    const bool hidden = i >= 10 && i < 25;
    vox.skin_hand_r = !hidden;
    const BodyPose pose = puppet_pose(p);
    voxelise_body(pose, g, f.sets, vox);
    const PoseResult r = tracker.update(f.input(g, i));
    EXPECT_EQ(r.state, TrackState::kTracking) << "frame " << i;
    if (hidden) {
      EXPECT_EQ(r.hands, HandsCase::kOne) << "frame " << i;
      const double e = joint_error(r, pose, idx(Joint::kHandR));
      worst = std::max(worst, e);
      last = e;
    }
  }
  return {worst, last};
}

TEST(Tracker, CarriesAHiddenHandWithTheTorso) {
  const auto [worst, last] = hidden_hand_walking(puppet_shoulders(fixed_legs()));
  std::printf("  hidden hand: worst %.1f mm, last %.1f mm\n", 1000 * worst, 1000 * last);
  EXPECT_LT(worst, 0.06);
  // Left where it was last seen, the hand trails the walk and the turn (0.48 m
  // by frame 24).
  TrackerOptions o = puppet_shoulders(fixed_legs());
  o.carry_hands_with_torso = false;
  const auto [worst_off, last_off] = hidden_hand_walking(o);
  std::printf("  kept in place: worst %.1f mm, last %.1f mm\n", 1000 * worst_off, 1000 * last_off);
  EXPECT_GT(last_off, 0.25);
}

// A skin piece at piece (from the neck joint) while the right hand is
// hidden: with the defaults one hand, the hidden one carried within 10 cm;
// with off it is taken for the second hand, 0.2 m or more off. Returns the
// hands' case of that run's frame 15.
HandsCase expect_skin_piece_not_a_hand(const Eigen::Vector3d& piece, const TrackerOptions& off) {
  std::vector<BodyPose> truth;
  const auto rs = run_hidden_hand({}, true, truth, piece);
  EXPECT_EQ(rs[15].hands, HandsCase::kOne);
  for (int i = 10; i < 20; ++i) {
    EXPECT_LT(joint_error(rs[static_cast<std::size_t>(i)], truth[static_cast<std::size_t>(i)],
                          idx(Joint::kHandR)),
              0.1)
        << "frame " << i;
  }
  std::vector<BodyPose> truth_off;
  const auto ro = run_hidden_hand(off, true, truth_off, piece);
  EXPECT_GT(joint_error(ro[15], truth_off[15], idx(Joint::kHandR)), 0.2);
  return ro[15].hands;
}

TEST(Tracker, DoesNotTakeAPieceOfTheFaceForAHand) {
  // Without the test the piece is the second hand.
  TrackerOptions o;
  o.hands_outside_head = false;
  expect_skin_piece_not_a_hand({-0.05, 0, 0.05}, o);
}

TEST(Tracker, DoesNotTakeASkinPieceJustBelowTheHeadForAHand) {
  // The piece at the nape, 0.12 m from the puppet's head centre (0.032 h
  // above the neck joint): about 1.1 R_head (L / 16) from the fitted head
  // sphere's centre, outside it, inside hand_head_clearance of it (as
  // mb/05_02's chin, cut from the face by its shading). With the head
  // sphere's own radius the piece is the second hand.
  TrackerOptions o;
  o.hand_head_clearance = 1;
  EXPECT_EQ(expect_skin_piece_not_a_hand({-0.05, 0, -0.055}, o), HandsCase::kTwoDistinct);
}

TEST(Tracker, FollowsATurnAroundWithoutSwappingSides) {
  const GridSpec g = GridSpec::default_volume(128);
  Tracker tracker(fixed_legs());
  std::vector<BodyPose> truth;
  const auto rs = run(
      tracker, g, 70,
      [](int i) {
        PuppetParams p;
        p.yaw = ramp(i, 5, 65, 0.0, kPi);
        p.arm_abduction = {0.35, 0.3};
        return p;
      },
      &truth);
  expect_tracked_well(rs, truth, 25, 70);
  // Facing -x at the end: the subject's left is now -y.
  const PoseResult& last = rs.back();
  EXPECT_LT(last.joints[static_cast<std::size_t>(idx(Joint::kHandL))].y(), 0);
  EXPECT_LT(last.back_to_front.x(), -0.9);
}

// Standing with the arms out, then turned by `turn` (rad) at frame 15 and
// held there: a turn between two frames.
PuppetParams sudden_turn(int i, double turn) {
  PuppetParams p;
  p.yaw = i < 15 ? 0.0 : turn;
  p.arm_abduction = {0.5, 0.5};
  return p;
}

// The angle between the estimated facing and the turned body's.
double facing_error(const PoseResult& r, double turn) {
  const Eigen::Vector3d want(std::cos(turn), std::sin(turn), 0);
  return std::acos(std::clamp(r.back_to_front.dot(want), -1.0, 1.0));
}

TEST(Tracker, TakesTheFacingAgainAfterATurnFasterThanTheStep) {
  // The body turns 60 degrees between two frames (more than facing_max_step,
  // 40 degrees) and stays turned: the first fit is held back, the second
  // agrees with it and is taken. Holding on would keep the facing stale.
  const GridSpec g = GridSpec::default_volume(128);
  constexpr double kTurn = 1.05;
  const auto script = [](int i) { return sudden_turn(i, kTurn); };
  Tracker tracker(fixed_legs());
  std::vector<BodyPose> truth;
  const auto rs = run(tracker, g, 25, script, &truth);
  ASSERT_EQ(rs.back().state, TrackState::kTracking) << describe(rs.back(), truth.back());
  EXPECT_EQ(rs[15].facing_fix, 2);
  EXPECT_EQ(rs[16].facing_fix, 3);
  EXPECT_LT(facing_error(rs.back(), kTurn), 0.15);
  EXPECT_TRUE(sides_kept(rs.back(), truth.back())) << describe(rs.back(), truth.back());
  // Off: the facing before the turn is kept.
  TrackerOptions o = fixed_legs();
  o.facing_recover = false;
  Tracker held(o);
  const auto rh = run(held, g, 25, script);
  ASSERT_EQ(rh.back().state, TrackState::kTracking);
  EXPECT_GT(facing_error(rh.back(), kTurn), 0.7);
}

TEST(Tracker, TakesTheFacingsSignFromTheFaceAfterATurnPastARightAngle) {
  // A sudden 100 degree turn: the face shell's normal signed by the
  // previous direction reads it as an 80 degree turn the other way, and the
  // facing taken again (facing_recover) would face backwards. The face
  // centroid's side of the head gives the right sign.
  const GridSpec g = GridSpec::default_volume(128);
  constexpr double kTurn = 1.75;
  const auto script = [](int i) { return sudden_turn(i, kTurn); };
  Tracker tracker(fixed_legs());
  std::vector<BodyPose> truth;
  const auto rs = run(tracker, g, 25, script, &truth);
  ASSERT_EQ(rs.back().state, TrackState::kTracking) << describe(rs.back(), truth.back());
  EXPECT_LT(facing_error(rs.back(), kTurn), 0.15);
  EXPECT_TRUE(sides_kept(rs.back(), truth.back())) << describe(rs.back(), truth.back());
  TrackerOptions o = fixed_legs();
  o.face_sign_margin = 0;
  Tracker by_previous(o);
  const auto rp = run(by_previous, g, 25, script);
  EXPECT_TRUE(rp.back().state != TrackState::kTracking || facing_error(rp.back(), kTurn) > 1.0)
      << to_string(rp.back().state) << " " << facing_error(rp.back(), kTurn);
}

TEST(Tracker, TakesTheSmallerTurnsSignAfterATurnWhenTheFaceDoesNotTell) {
  // A sudden 86 degree turn with the face's side of the head not used
  // (face_sign_margin 0, as when the face is not seen): the facing taken
  // again (facing_recover) gets the sign of the smaller turn from the held
  // direction (recover_sign_from_held); the last held fit's sign, read
  // across the right angle, faces backwards.
  const GridSpec g = GridSpec::default_volume(128);
  constexpr double kTurn = 1.5;
  const auto script = [](int i) { return sudden_turn(i, kTurn); };
  TrackerOptions o = fixed_legs();
  o.face_sign_margin = 0;
  Tracker tracker(o);
  std::vector<BodyPose> truth;
  const auto rs = run(tracker, g, 25, script, &truth);
  ASSERT_EQ(rs.back().state, TrackState::kTracking) << describe(rs.back(), truth.back());
  EXPECT_EQ(rs[15].facing_fix, 2);
  EXPECT_EQ(rs[16].facing_fix, 3);
  EXPECT_LT(facing_error(rs.back(), kTurn), 0.15);
  EXPECT_TRUE(sides_kept(rs.back(), truth.back())) << describe(rs.back(), truth.back());
  o.recover_sign_from_held = false;
  Tracker by_fit(o);
  const auto rf = run(by_fit, g, 25, script);
  EXPECT_TRUE(rf.back().state != TrackState::kTracking || facing_error(rf.back(), kTurn) > 2.5)
      << to_string(rf.back().state) << " " << facing_error(rf.back(), kTurn);
}

TEST(Tracker, FindsTheElbowsOfBentArmsHangingAtTheSides) {
  // Upper arms against the torso, forearms forward: the forearm sphere holds
  // torso voxels, and the elbow must come from the two arm lengths and the
  // limb voxels rather than from the forearm set's axis.
  const GridSpec g = GridSpec::default_volume(128);
  Tracker tracker(puppet_shoulders());
  std::vector<BodyPose> truth;
  const auto rs = run(
      tracker, g, 20,
      [](int i) {
        PuppetParams p;
        p.arm_abduction = {0.12, 0.12};
        p.elbow_flexion = {ramp(i, 0, 10, 0.3, 1.3), ramp(i, 0, 10, 0.3, 1.3)};
        return p;
      },
      &truth);
  print_worst(rs, truth);
  for (std::size_t i = 0; i < rs.size(); ++i) {
    ASSERT_EQ(rs[i].state, TrackState::kTracking) << describe(rs[i], truth[i]);
    for (Joint k : {Joint::kElbowL, Joint::kElbowR}) {
      EXPECT_LT(joint_error(rs[i], truth[i], idx(k)), 0.05)
          << "frame " << i << " " << describe(rs[i], truth[i]);
    }
  }
}

TEST(Tracker, KeepsItsFacingDirectionSteady) {
  // D_b2f from the face shell and the torso's depth axis, its sign kept
  // from frame to frame: within a few degrees of the truth on a still pose
  // and through a quarter turn.
  const GridSpec g = GridSpec::default_volume(128);
  Tracker tracker;
  std::vector<BodyPose> truth;
  const auto rs = run(
      tracker, g, 40,
      [](int i) {
        PuppetParams p;
        p.yaw = ramp(i, 10, 30, 0.0, kPi / 2);
        return p;
      },
      &truth);
  for (std::size_t i = 0; i < rs.size(); ++i) {
    ASSERT_EQ(rs[i].state, TrackState::kTracking);
    const Eigen::Vector3d f = truth[i].head_forward;
    const double cosang = rs[i].back_to_front.normalized().dot(f);
    EXPECT_GT(cosang, std::cos(10 * kPi / 180)) << "frame " << i;
  }
}

TEST(Tracker, FlagsAnEmptyVolumeAndRecovers) {
  const GridSpec g = GridSpec::default_volume(64);
  Tracker tracker;
  Frame f;
  const BodyPose pose = puppet_pose({});
  voxelise_body(pose, g, f.sets);
  EXPECT_EQ(tracker.update(f.input(g, 0)).state, TrackState::kTracking);
  const Occupancy empty(g);
  const PoseResult lost = tracker.update(TrackerInput{g, &empty, {}, {}, 1, {}});
  EXPECT_EQ(lost.state, TrackState::kLost);
  EXPECT_TRUE(lost.has_joints);
  for (bool t : lost.tracked) EXPECT_FALSE(t);
  EXPECT_NE(std::string(lost.reason), "");
  EXPECT_EQ(tracker.update(f.input(g, 2)).state, TrackState::kTracking);
}

TEST(Tracker, InitialisesAgainWithJoinedHandsOnceTheBodyIsMeasured) {
  // Tracked over a whole refine period, then an empty volume (lost), then
  // the person back with the hands joined in front: the paper's
  // initialisation needs two distinct forearms; the warm one takes the
  // measured body and the joined hands.
  const GridSpec g = GridSpec::default_volume(128);
  PuppetParams hold;  // arms forward, hands joined in front
  hold.arm_flexion = {1.2, 1.2};
  hold.arm_abduction = {-0.5, -0.5};
  hold.elbow_flexion = {0, 0};
  const auto play = [&](Tracker& tracker, std::vector<PoseResult>& rs) {
    Frame f;
    voxelise_body(puppet_pose({}), g, f.sets);
    for (int i = 0; i < 35; ++i) rs.push_back(tracker.update(f.input(g, i)));
    const Occupancy empty(g);
    rs.push_back(tracker.update(TrackerInput{g, &empty, {}, {}, 35, {}}));
    voxelise_body(puppet_pose(hold), g, f.sets);
    for (int i = 36; i < 40; ++i) rs.push_back(tracker.update(f.input(g, i)));
  };
  // The arms hang nearly straight over the refine frames, where several arm
  // pairs fit the hull alike (MeasuresTheArms* cover the measurement): the
  // fixed pair here, so that the elbows test the warm initialisation only.
  TrackerOptions wo = fixed_legs();
  wo.measure_arms = false;
  Tracker warm(wo);
  std::vector<PoseResult> rs;
  play(warm, rs);
  ASSERT_EQ(rs[34].state, TrackState::kTracking);
  EXPECT_EQ(rs[35].state, TrackState::kLost);
  ASSERT_EQ(rs[36].state, TrackState::kTracking) << rs[36].reason;
  EXPECT_TRUE(rs[36].warm_init);
  EXPECT_EQ(rs[36].hands, HandsCase::kJoined);
  EXPECT_EQ(rs[36].body.arm, rs[34].body.arm);  // the measured body, kept
  EXPECT_EQ(rs[36].body.shoulder_half_width, rs[34].body.shoulder_half_width);
  const BodyPose truth = puppet_pose(hold);
  for (Joint k : {Joint::kHandL, Joint::kHandR, Joint::kElbowL, Joint::kElbowR}) {
    EXPECT_LT(joint_error(rs.back(), truth, idx(k)), 0.06)
        << kJointNames[static_cast<std::size_t>(idx(k))] << " " << describe(rs.back(), truth);
  }
  EXPECT_TRUE(sides_kept(rs.back(), truth)) << describe(rs.back(), truth);
  // Off: the paper's initialisation waits for distinct forearms.
  TrackerOptions o = wo;
  o.warm_reinit = false;
  Tracker cold(o);
  std::vector<PoseResult> rc;
  play(cold, rc);
  EXPECT_EQ(rc.back().state, TrackState::kLost);
  EXPECT_NE(std::string(rc.back().reason).find("one hand blob"), std::string::npos)
      << rc.back().reason;
}

TEST(Tracker, StaysInInitUntilTheAssumptionsHold) {
  const GridSpec g = GridSpec::default_volume(64);
  Tracker tracker;
  Frame f;
  // Hands above the head, then feet together: no initialisation.
  PuppetParams up;
  up.arm_flexion = {2.9, 2.9};
  voxelise_body(puppet_pose(up), g, f.sets);
  PoseResult r = tracker.update(f.input(g, 0));
  EXPECT_EQ(r.state, TrackState::kInit);
  EXPECT_FALSE(r.has_joints);
  PuppetParams joined_feet;
  joined_feet.hip_abduction = {-0.12, -0.12};
  voxelise_body(puppet_pose(joined_feet), g, f.sets);
  r = tracker.update(f.input(g, 1));
  EXPECT_EQ(r.state, TrackState::kInit);
  EXPECT_NE(std::string(r.reason).find("feet"), std::string::npos) << r.reason;
  voxelise_body(puppet_pose({}), g, f.sets);
  EXPECT_EQ(tracker.update(f.input(g, 2)).state, TrackState::kTracking);
}

TEST(Tracker, FlagsAPersonLeavingTheVolumeAndResumes) {
  const GridSpec g = GridSpec::default_volume(128);
  Tracker tracker;
  std::vector<BodyPose> truth;
  // Walk out through +x (beyond 1 m) and come back.
  const auto rs = run(
      tracker, g, 60,
      [](int i) {
        PuppetParams p;
        const double x = i < 30 ? ramp(i, 0, 30, 0.0, 1.3) : ramp(i, 30, 60, 1.3, 0.0);
        p.position = {x, 0.0};
        return p;
      },
      &truth);
  int lost = 0;
  for (int i = 20; i < 40; ++i) lost += rs[static_cast<std::size_t>(i)].state == TrackState::kLost;
  EXPECT_GT(lost, 5);
  EXPECT_EQ(rs[5].state, TrackState::kTracking);
  EXPECT_EQ(rs.back().state, TrackState::kTracking);
  EXPECT_LT(mean_error(rs.back(), truth.back()), 0.06);
}

TEST(Tracker, RejectsABadInputGrid) {
  Tracker tracker;
  const Occupancy hull(GridSpec::default_volume(32));
  EXPECT_THROW(tracker.update(TrackerInput{GridSpec::default_volume(64), &hull, {}, {}, 0, {}}),
               ContractError);
}

TEST(Tracker, MeasuresTheShouldersHalfWidth) {
  // Over the refine frames the shoulders' half width comes from the hull's
  // side at shoulder height, not from the fixed ratio.
  const GridSpec g = GridSpec::default_volume(128);
  Tracker tracker;
  std::vector<BodyPose> truth;
  const auto rs = run(
      tracker, g, 35,
      [](int i) {
        PuppetParams p;
        p.arm_abduction = {0.25 + 0.01 * (i % 5), 0.25};
        return p;
      },
      &truth);
  ASSERT_EQ(rs.back().state, TrackState::kTracking) << describe(rs.back(), truth.back());
  const BodyPose& t = truth.back();
  const double half = 0.5 * (t.joints[static_cast<std::size_t>(idx(Joint::kShoulderL))] -
                             t.joints[static_cast<std::size_t>(idx(Joint::kShoulderR))])
                                .norm();
  EXPECT_NEAR(rs.back().body.shoulder_half_width, half, 0.025);
  // The fixed ratio differs from it, so the test tells the two apart.
  TrackerOptions fixed;
  fixed.measure_shoulders = false;
  fixed.shoulder_half_width_ratio = 0.2;
  Tracker plain(fixed);
  const auto rp = run(plain, g, 3, [](int) { return PuppetParams{}; });
  EXPECT_NEAR(rp.back().body.shoulder_half_width, 0.2 * rp.back().body.stature, 1e-9);
}

TEST(Tracker, MeasuresTheShouldersHalfWidthWhenTheTrackStartsInATPose) {
  // The arms held out sideways (a T pose) for the first 22 of the 30 refine
  // frames, too many for the widths' low quantile to pass over, then
  // lowered: at shoulder height the hull runs on along the arms, so only the
  // frames whose hands hang below the shoulders measure their width.
  const GridSpec g = GridSpec::default_volume(128);
  const auto script = [](int i) {
    PuppetParams p;
    const double a = ramp(i, 22, 24, 1.2, 0.25 + 0.01 * (i % 5));
    p.arm_abduction = {a, a};
    p.elbow_flexion = {0.1, 0.1};
    return p;
  };
  const auto half_of = [](const BodyPose& t) {
    return 0.5 * (t.joints[static_cast<std::size_t>(idx(Joint::kShoulderL))] -
                  t.joints[static_cast<std::size_t>(idx(Joint::kShoulderR))])
                     .norm();
  };
  Tracker tracker;
  std::vector<BodyPose> truth;
  const auto rs = run(tracker, g, 35, script, &truth);
  ASSERT_EQ(rs.back().state, TrackState::kTracking) << describe(rs.back(), truth.back());
  EXPECT_NEAR(rs.back().body.shoulder_half_width, half_of(truth.back()), 0.025);
  // Every frame's width instead: the held-out arms widen the shoulders.
  TrackerOptions all;
  all.shoulder_extent_hand_drop_ratio = 0;
  all.shoulder_extent_max_ratio = 0;
  Tracker plain(all);
  std::vector<BodyPose> truth_all;
  const auto ra = run(plain, g, 35, script, &truth_all);
  ASSERT_EQ(ra.back().state, TrackState::kTracking);
  EXPECT_GT(ra.back().body.shoulder_half_width, half_of(truth_all.back()) + 0.04);
  std::printf("  half width: truth %.3f m, hung arms %.3f, every frame %.3f\n",
              half_of(truth.back()), rs.back().body.shoulder_half_width,
              ra.back().body.shoulder_half_width);
}

TEST(Tracker, MeasuresTheShouldersDrop) {
  // Over the refine frames the shoulders' height below B comes from the top
  // of the hull over them: a wrong fixed ratio is corrected.
  const GridSpec g = GridSpec::default_volume(128);
  const auto script = [](int i) {
    PuppetParams p;
    p.arm_abduction = {0.25 + 0.01 * (i % 5), 0.25};
    return p;
  };
  const auto height_error = [](const PoseResult& r, const BodyPose& t) {
    double e = 0;
    for (Joint k : {Joint::kShoulderL, Joint::kShoulderR}) {
      const auto i = static_cast<std::size_t>(idx(k));
      e = std::max(e, std::abs(r.joints[i].z() - t.joints[i].z()));
    }
    return e;
  };
  TrackerOptions o;
  o.measure_shoulder_drop = true;
  o.shoulder_top_ratio = 0.03;   // the puppet's joints lie deeper below the top (see above)
  o.shoulder_drop_ratio = 0.05;  // the puppet's is 0.10
  Tracker measured(o);
  std::vector<BodyPose> truth;
  const auto rs = run(measured, g, 35, script, &truth);
  ASSERT_EQ(rs.back().state, TrackState::kTracking) << describe(rs.back(), truth.back());
  EXPECT_LT(height_error(rs.back(), truth.back()), 0.025) << describe(rs.back(), truth.back());
  EXPECT_GT(rs.back().body.shoulder_drop, 0.08 * rs.back().body.stature);
  o.measure_shoulder_drop = false;
  Tracker fixed(o);
  std::vector<BodyPose> truth_fixed;
  const auto rf = run(fixed, g, 35, script, &truth_fixed);
  ASSERT_EQ(rf.back().state, TrackState::kTracking);
  EXPECT_GT(height_error(rf.back(), truth_fixed.back()), 0.05);
}

TEST(Tracker, FollowsTheHeadOnABentNeck) {
  // Head and neck bend forward by 0.5 rad about the base of the neck: the
  // head axis (neck to head top) follows, found from the neck below the
  // head sphere, and the head top from the crown of the hull.
  const GridSpec g = GridSpec::default_volume(128);
  const auto script = [](int i) {
    PuppetParams p;
    p.neck_flexion = std::clamp(0.03 * (i - 10), 0.0, 0.5);
    return p;
  };
  const auto axis_error = [](const PoseResult& r, const BodyPose& t) {
    const auto at = [](const auto& j, Joint k) { return j[static_cast<std::size_t>(idx(k))]; };
    const Eigen::Vector3d a = (at(r.joints, Joint::kHeadTop) - at(r.joints, Joint::kNeck));
    const Eigen::Vector3d b = (at(t.joints, Joint::kHeadTop) - at(t.joints, Joint::kNeck));
    return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0));
  };
  Tracker tracker;
  std::vector<BodyPose> truth;
  const auto rs = run(tracker, g, 40, script, &truth);
  ASSERT_EQ(rs.back().state, TrackState::kTracking) << describe(rs.back(), truth.back());
  EXPECT_LT(axis_error(rs.back(), truth.back()), 0.15) << describe(rs.back(), truth.back());
  EXPECT_LT(joint_error(rs.back(), truth.back(), idx(Joint::kNeck)), 0.02);
  EXPECT_LT(joint_error(rs.back(), truth.back(), idx(Joint::kHeadTop)), 0.025);
}

// How far ahead of the puppet's (facing +x) a pair of joints is, on average.
double pair_ahead(const PoseResult& r, const BodyPose& t, Joint a, Joint b) {
  double ahead = 0;
  for (Joint k : {a, b}) {
    const auto i = static_cast<std::size_t>(idx(k));
    ahead += 0.5 * (r.joints[i].x() - t.joints[i].x());
  }
  return ahead;
}

TEST(Tracker, PlacesTheShouldersAtTheChestsDepthUnderAHeadCarriedForward) {
  // The head and neck bent forward by 0.5 rad carry the Head joint (B) 5 cm
  // ahead of the chest: shoulders level with B lie 2.5 cm ahead of the
  // puppet's. At the middle of the hull's depth at their height
  // (shoulder_depth_centre) they stay within a few millimetres of them.
  const GridSpec g = GridSpec::default_volume(128);
  const auto script = [](int i) {
    PuppetParams p;
    p.arm_abduction = {0.35, 0.35};
    p.neck_flexion = std::clamp(0.05 * (i - 10), 0.0, 0.5);
    return p;
  };
  const auto shoulders = [](const PoseResult& r, const BodyPose& t) {
    return pair_ahead(r, t, Joint::kShoulderL, Joint::kShoulderR);
  };
  Tracker tracker(puppet_shoulders());
  std::vector<BodyPose> truth;
  const auto rs = run(tracker, g, 40, script, &truth);
  ASSERT_EQ(rs.back().state, TrackState::kTracking) << describe(rs.back(), truth.back());
  TrackerOptions o = puppet_shoulders();
  o.shoulder_depth_centre = false;
  Tracker level(o);
  const auto rl = run(level, g, 40, script);
  ASSERT_EQ(rl.back().state, TrackState::kTracking);
  std::printf(
      "  shoulders ahead of the puppet's: at the chest's depth %.3f m, level with B %.3f m\n",
      shoulders(rs.back(), truth.back()), shoulders(rl.back(), truth.back()));
  EXPECT_LT(std::abs(shoulders(rs.back(), truth.back())), 0.012)
      << describe(rs.back(), truth.back());
  EXPECT_GT(shoulders(rl.back(), truth.back()), 0.02);
}

// Legs apart (0.12 rad each), stepping on the spot: the gap between them
// is seen below the torso on every frame.
PuppetParams stepping_legs_apart(int i) {
  PuppetParams p;
  p.hip_abduction = {0.12, 0.12};
  p.hip_flexion = {0.1 * std::sin(0.3 * i), -0.1 * std::sin(0.3 * i)};
  return p;
}

TEST(Tracker, MeasuresHowFarTheHipsLieAheadOfTheSpine) {
  // The puppet's hip joints lie 5 cm ahead of its spine (as the CMU mb
  // skeletons' do), where the hips' prior on the torso frame puts them on
  // its axis. Measured from the upright thighs over the refine frames
  // (measure_hip_forward), the prior moves to them.
  const GridSpec g = GridSpec::default_volume(128);
  const auto script = [](int i) {
    PuppetParams p = stepping_legs_apart(i);
    p.hip_forward = 0.03;
    return p;
  };
  const auto hips = [](const PoseResult& r, const BodyPose& t) {
    return pair_ahead(r, t, Joint::kHipL, Joint::kHipR);
  };
  Tracker tracker;
  std::vector<BodyPose> truth;
  const auto rs = run(tracker, g, 40, script, &truth);
  ASSERT_EQ(rs.back().state, TrackState::kTracking) << describe(rs.back(), truth.back());
  TrackerOptions o;
  o.measure_hip_forward = false;
  Tracker axis(o);
  const auto ra = run(axis, g, 40, script);
  ASSERT_EQ(ra.back().state, TrackState::kTracking);
  std::printf(
      "  hips ahead of the puppet's: measured %.3f m (hip_forward %.3f m), on the axis %.3f m\n",
      hips(rs.back(), truth.back()), rs.back().body.hip_forward, hips(ra.back(), truth.back()));
  EXPECT_GT(rs.back().body.hip_forward, 0.03);
  EXPECT_LT(std::abs(hips(rs.back(), truth.back())), 0.015) << describe(rs.back(), truth.back());
  EXPECT_LT(hips(ra.back(), truth.back()), -0.03);
  // Hips on the spine measure no offset.
  Tracker plain;
  const auto rp = run(plain, g, 40, stepping_legs_apart);
  ASSERT_EQ(rp.back().state, TrackState::kTracking);
  std::printf("  hips on the spine: hip_forward %.3f m\n", rp.back().body.hip_forward);
  EXPECT_LT(std::abs(rp.back().body.hip_forward), 0.015);
}

TEST(Tracker, StartsWithAKnownBodyFromAnEarlierPass) {
  // A body measured over a whole refine period (legs apart: the crotch is
  // seen), handed to a fresh tracker of the same frames: its first frame
  // already has the measured pelvis, where the measuring tracker's first
  // frame still had the fixed ratio (set 8 cm low here).
  const GridSpec g = GridSpec::default_volume(128);
  TrackerOptions o = fixed_legs();
  o.pelvis_ratio += 0.05;
  Tracker measuring(o);
  std::vector<BodyPose> truth;
  const auto rm = run(measuring, g, 31, stepping_legs_apart, &truth);
  const PoseResult& done = rm.back();
  ASSERT_EQ(done.state, TrackState::kTracking) << describe(done, truth.back());
  ASSERT_EQ(done.body_frames, TrackerOptions{}.refine_frames);
  ASSERT_GT(done.body.crotch_drop, 0);
  EXPECT_LT(rm.front().body_frames, done.body_frames);

  Tracker known(o);
  known.set_known_body(done.body);
  const auto rk = run(known, g, 3, stepping_legs_apart);
  ASSERT_EQ(rk.front().state, TrackState::kTracking) << rk.front().reason;
  EXPECT_TRUE(rk.front().warm_init);
  EXPECT_EQ(rk.front().body_frames, done.body_frames);
  EXPECT_EQ(rk.front().body.crotch_drop, done.body.crotch_drop);
  EXPECT_EQ(rk.back().body.pelvis_drop, done.body.pelvis_drop);  // kept, not refined
  const double pelvis_known = joint_error(rk.front(), truth.front(), idx(Joint::kPelvis));
  const double pelvis_fixed = joint_error(rm.front(), truth.front(), idx(Joint::kPelvis));
  EXPECT_LT(pelvis_known, 0.06) << describe(rk.front(), truth.front());
  EXPECT_LT(pelvis_known, pelvis_fixed - 0.03);

  // A body of another height is someone else's: the track measures its own.
  Anthropometry taller = done.body;
  taller.stature *= 1.1;
  Tracker other(o);
  other.set_known_body(taller);
  const auto ro = run(other, g, 2, stepping_legs_apart);
  ASSERT_EQ(ro.front().state, TrackState::kTracking) << ro.front().reason;
  EXPECT_FALSE(ro.front().warm_init);
  EXPECT_LT(ro.back().body_frames, done.body_frames);
  EXPECT_NEAR(ro.front().body.stature, done.body.stature, 0.02);
  // Up to 8 % taller than the body is still them (warm_reinit_above: a
  // skip, a run), shorter by more than 5 % is not (warm_reinit_below).
  for (const double f : {1 / 1.07, 1.06}) {
    Anthropometry body = done.body;
    body.stature *= f;
    Tracker t(o);
    t.set_known_body(body);
    const auto r = run(t, g, 1, stepping_legs_apart);
    ASSERT_EQ(r.front().state, TrackState::kTracking) << r.front().reason;
    EXPECT_EQ(r.front().warm_init, f < 1) << "known body " << f << " of the measured";
  }

  EXPECT_THROW(other.set_known_body(Anthropometry{}), Error);
}

TEST(Tracker, MeasuresTheCrotchAndPlacesThePelvisFromIt) {
  // Legs apart: the gap between them is seen below the torso, and the
  // pelvis and hips follow it rather than the fixed ratio from B.
  const GridSpec g = GridSpec::default_volume(128);
  Tracker tracker(fixed_legs());
  std::vector<BodyPose> truth;
  const auto rs = run(tracker, g, 35, stepping_legs_apart, &truth);
  const PoseResult& last = rs.back();
  ASSERT_EQ(last.state, TrackState::kTracking) << describe(last, truth.back());
  const double h = last.body.stature;
  EXPECT_GT(last.body.crotch_drop, 0.3 * h);
  EXPECT_LT(last.body.crotch_drop, 0.5 * h);
  EXPECT_NEAR(last.body.pelvis_drop, last.body.crotch_drop - 0.095 * h, 1e-9);
  for (Joint k : {Joint::kPelvis, Joint::kHipL, Joint::kHipR}) {
    EXPECT_LT(joint_error(last, truth.back(), idx(k)), 0.06) << describe(last, truth.back());
  }
  // Not measured when turned off: the fixed ratio from B.
  TrackerOptions fixed;
  fixed.measure_crotch = false;
  Tracker plain(fixed);
  const auto rp = run(plain, g, 5, [](int) { return PuppetParams{}; });
  ASSERT_EQ(rp.back().state, TrackState::kTracking);
  EXPECT_EQ(rp.back().body.crotch_drop, 0);
  EXPECT_NEAR(rp.back().body.pelvis_drop, fixed.pelvis_ratio * rp.back().body.stature, 1e-9);
}

TEST(Tracker, BoundsTheMeasuredCrotch) {
  // A crotch measured too low (legs whose gap the cameras do not carve) is
  // held at crotch_max_ratio below B, and the pelvis and hips with it.
  const GridSpec g = GridSpec::default_volume(128);
  const auto script = stepping_legs_apart;
  TrackerOptions free_opt = fixed_legs();
  free_opt.crotch_max_ratio = 0;
  Tracker free_tracker(free_opt);
  const PoseResult measured = run(free_tracker, g, 35, script).back();
  ASSERT_EQ(measured.state, TrackState::kTracking);
  const double h = measured.body.stature;
  const double bound = measured.body.crotch_drop / h - 0.03;
  TrackerOptions bounded_opt = fixed_legs();
  bounded_opt.crotch_max_ratio = bound;
  Tracker bounded_tracker(bounded_opt);
  const PoseResult bounded = run(bounded_tracker, g, 35, script).back();
  ASSERT_EQ(bounded.state, TrackState::kTracking);
  EXPECT_NEAR(bounded.body.crotch_drop, bound * bounded.body.stature, 1e-9);
  EXPECT_NEAR(
      bounded.body.pelvis_drop,
      bounded.body.crotch_drop - bounded_opt.pelvis_above_crotch_ratio * bounded.body.stature,
      1e-9);
  // The default bound leaves this puppet's crotch as measured.
  Tracker plain(fixed_legs());
  EXPECT_NEAR(run(plain, g, 35, script).back().body.crotch_drop, measured.body.crotch_drop, 1e-9);
}

TEST(Tracker, MeasuresTheLegLengthFromTheHipsToTheSoles) {
  // Fixed ratios 12 % short of the puppet's legs (thigh + calf = 0.54 h):
  // the leg length is measured over the refine frames as the hips' prior's
  // reach to the sole-anchored ankles, and the knees and hips follow it.
  const GridSpec g = GridSpec::default_volume(128);
  const auto script = stepping_legs_apart;
  TrackerOptions o;
  o.thigh_ratio = 0.22;
  o.calf_ratio = 0.255;
  o.hip_above_crotch_ratio = 0.023;  // the puppet's (see fixed_legs)
  Tracker measured(o);
  std::vector<BodyPose> truth;
  const auto rs = run(measured, g, 40, script, &truth);
  const PoseResult& last = rs.back();
  ASSERT_EQ(last.state, TrackState::kTracking) << describe(last, truth.back());
  const double h = 1.75;  // PuppetParams' height
  const double leg = last.body.thigh + last.body.calf;
  EXPECT_NEAR(leg, 0.54 * h, 0.03);
  EXPECT_NEAR(last.body.thigh / leg, 0.22 / 0.475, 1e-9);  // the ratios' split
  for (Joint k : {Joint::kKneeL, Joint::kKneeR, Joint::kHipL, Joint::kHipR}) {
    EXPECT_LT(joint_error(last, truth.back(), idx(k)), 0.05) << describe(last, truth.back());
  }
  // Off: the fixed ratios' short legs, and knees far off.
  o.leg_length_quantile = 0;
  Tracker fixed(o);
  const auto rf = run(fixed, g, 40, script);
  ASSERT_EQ(rf.back().state, TrackState::kTracking);
  EXPECT_NEAR(rf.back().body.thigh + rf.back().body.calf, 0.475 * rf.back().body.stature, 1e-9);
  EXPECT_GT(joint_error(rf.back(), truth.back(), idx(Joint::kKneeL)), 0.05);
}

TEST(Tracker, FindsTheAnkleOfAPointedFoot) {
  // A tendu: the left leg stretched back, its foot pointed along the shank
  // with the toes on the floor. The far end of the lower leg is the toes,
  // not the sole: the ankle sits a foot's length short of it (the foot's
  // reach measured while standing), and the knee and hip follow.
  const GridSpec g = GridSpec::default_volume(128);
  const auto script = [](int i) {
    PuppetParams p;
    if (i < 35) return p;  // standing while the body is measured
    const double s = std::min(1.0, (i - 35) / 10.0);
    p.hip_flexion = {-0.75 * s, 0};
    p.foot_point = {1.5 * s, 0};
    return p;
  };
  const auto worst = [&](const TrackerOptions& o) {
    Tracker tracker(o);
    std::vector<BodyPose> truth;
    const auto rs = run(tracker, g, 60, script, &truth);
    double foot = 0;
    double knee = 0;
    for (std::size_t i = 45; i < rs.size(); ++i) {
      EXPECT_EQ(rs[i].state, TrackState::kTracking) << describe(rs[i], truth[i]);
      foot = std::max(foot, joint_error(rs[i], truth[i], idx(Joint::kFootL)));
      knee = std::max(knee, joint_error(rs[i], truth[i], idx(Joint::kKneeL)));
    }
    return std::pair{foot, knee};
  };
  const auto [foot, knee] = worst(TrackerOptions{});
  EXPECT_LT(foot, 0.05);
  EXPECT_LT(knee, 0.05);
  TrackerOptions sole;
  sole.pointed_foot_fraction = 0;  // the sole anchors every foot
  const auto [foot_sole, knee_sole] = worst(sole);
  std::printf("  worst foot %.0f mm, knee %.0f mm (sole-anchored: %.0f, %.0f mm)\n", foot * 1e3,
              knee * 1e3, foot_sole * 1e3, knee_sole * 1e3);
  EXPECT_GT(foot_sole, foot + 0.04);
}

TEST(Tracker, KeepsTheLegsOnTheirSidesThroughFastStrides) {
  // Running strides: each calf swings past the other leg's segments; the
  // legs' components below the crotch keep every voxel on its own side.
  const GridSpec g = GridSpec::default_volume(128);
  Tracker tracker;
  std::vector<BodyPose> truth;
  const auto script = [](int i) {
    PuppetParams p;
    if (i < 35) return p;  // standing while the body is measured
    const double ph = 1.0 * (i - 35);
    p.hip_flexion = {0.7 * std::sin(ph), -0.7 * std::sin(ph)};
    p.knee_flexion = {0.8 + 0.8 * std::sin(ph - 1.2), 0.8 - 0.8 * std::sin(ph - 1.2)};
    return p;
  };
  const auto rs = run(tracker, g, 80, script, &truth);
  int bad = 0;
  int split = 0;
  for (std::size_t i = 35; i < rs.size(); ++i) {
    ASSERT_EQ(rs[i].state, TrackState::kTracking) << describe(rs[i], truth[i]);
    split += rs[i].legs_split ? 1 : 0;
    bad += legs_off(rs[i], truth[i]);
  }
  EXPECT_LE(bad, 4);
  EXPECT_GT(split, 30);  // of 45 stride frames
}

// Adds to the sets a vertical column of voxels (radius r, from z0 to z1)
// standing apart from the body: a ghost of the visual hull.
void add_ghost(const GridSpec& g, const Eigen::Vector3d& base, double r, double z0, double z1,
               SyntheticSets& sets) {
  for (std::uint32_t i = 0; i < static_cast<std::uint32_t>(g.count()); ++i) {
    const Eigen::Vector3d c = g.centre(i);
    if (c.z() < z0 || c.z() > z1 || (c - base).head<2>().norm() > r || sets.hull.get(i)) continue;
    sets.hull.set(i);
    sets.surface.push_back(i);
  }
  std::sort(sets.surface.begin(), sets.surface.end());
}

// Standing for 35 frames while the body is measured, then walking strides.
PuppetParams strides_after_standing(int i) {
  PuppetParams p;
  if (i < 35) return p;
  const double ph = 0.35 * (i - 35);
  p.hip_flexion = {0.4 * std::sin(ph), -0.4 * std::sin(ph)};
  p.knee_flexion = {0.3 + 0.3 * std::sin(ph - 1.2), 0.3 - 0.3 * std::sin(ph - 1.2)};
  return p;
}

TEST(Tracker, LeavesAGhostBelowTheCrotchOutOfTheLegs) {
  // Strides seen from the room's corners leave phantom volumes in the hull
  // at the crossings of the two legs' silhouette cones: here a column at
  // knee height behind the body, at the right knee's depth and the left
  // knee's side, apart from both legs. The legs split below the crotch into
  // their two components, and a voxel in neither counts for a leg only
  // within leg_stray_radius of its segments; without that the ghost is
  // mapped onto the right leg's segments, whose knee and foot follow it.
  const GridSpec g = GridSpec::default_volume(128);
  struct Count {
    int bad = 0, ghosts = 0, tracked = 0;
  };
  const auto count = [&](double stray_radius) {
    TrackerOptions o;
    o.leg_stray_radius = stray_radius;
    Tracker tracker(o);
    Frame f;
    Count c;
    for (int i = 0; i < 80; ++i) {
      const BodyPose pose = puppet_pose(strides_after_standing(i));
      voxelise_body(pose, g, f.sets);
      const Eigen::Vector3d kl = pose.joints[static_cast<std::size_t>(idx(Joint::kKneeL))];
      const Eigen::Vector3d kr = pose.joints[static_cast<std::size_t>(idx(Joint::kKneeR))];
      const bool ghost = i >= 35 && std::abs(kl.x() - kr.x()) > 0.15;
      if (ghost) add_ghost(g, Eigen::Vector3d(kr.x(), kl.y(), 0), 0.045, 0.25, 0.45, f.sets);
      const PoseResult r = tracker.update(f.input(g, i));
      if (i < 35) continue;
      c.tracked += r.state == TrackState::kTracking ? 1 : 0;
      c.ghosts += ghost ? 1 : 0;
      c.bad += legs_off(r, pose);
    }
    return c;
  };
  const Count with = count(TrackerOptions{}.leg_stray_radius);
  const Count without = count(0);
  std::printf(
      "  %d ghost frames of 45: %d knee and foot estimates off by more than 10 cm, %d "
      "without leg_stray_radius\n",
      with.ghosts, with.bad, without.bad);
  EXPECT_EQ(with.tracked, 45);
  EXPECT_GE(with.ghosts, 15);
  EXPECT_LE(with.bad, 2);
  EXPECT_GE(without.bad, with.bad + 10);
}

TEST(Tracker, PlacesThePelvisFromTheCrotchPriorWhenNoGapIsSeen) {
  // Seen only obliquely (a performer facing between two of four cameras)
  // the near thigh hides the gap between the legs, and the hull fills it
  // with the silhouette cones' ghosts down to the knees: here a column
  // between the thighs while the body is measured. No crotch is seen, so
  // with crotch_prior_ratio the crotch is placed that far below B once the
  // refine frames are over, the pelvis and the hips' prior from it, and the
  // legs split below it when they stride; without it the pelvis keeps the
  // fixed ratio and the legs are never split.
  const GridSpec g = GridSpec::default_volume(128);
  const auto go = [&](double prior, std::vector<PoseResult>& rs) {
    TrackerOptions o;
    o.crotch_prior_ratio = prior;
    Tracker tracker(o);
    Frame f;
    for (int i = 0; i < 60; ++i) {
      voxelise_body(puppet_pose(strides_after_standing(i)), g, f.sets);
      if (i < 35) add_ghost(g, Eigen::Vector3d::Zero(), 0.06, 0.3, 1.1, f.sets);
      rs.push_back(tracker.update(f.input(g, i)));
    }
  };
  const auto splits = [](const std::vector<PoseResult>& rs) {
    int n = 0;
    for (std::size_t i = 35; i < rs.size(); ++i) n += rs[i].legs_split ? 1 : 0;
    return n;
  };
  const double ratio = 0.4;
  std::vector<PoseResult> with, without;
  go(ratio, with);
  go(0, without);
  for (const auto* rs : {&with, &without}) {
    for (const PoseResult& r : *rs) ASSERT_EQ(r.state, TrackState::kTracking) << r.reason;
  }
  const TrackerOptions d;
  // No gap seen: nothing while the body is measured, the prior after.
  EXPECT_EQ(with[10].body.crotch_drop, 0);
  const Anthropometry& b = with.back().body;
  EXPECT_NEAR(b.crotch_drop, ratio * b.stature, 1e-9);
  EXPECT_NEAR(b.pelvis_drop, b.crotch_drop - d.pelvis_above_crotch_ratio * b.stature, 1e-9);
  EXPECT_NEAR(b.hip_drop, b.crotch_drop - d.hip_above_crotch_ratio * b.stature, 1e-9);
  const Anthropometry& nb = without.back().body;
  EXPECT_EQ(nb.crotch_drop, 0);
  EXPECT_NEAR(nb.pelvis_drop, d.pelvis_ratio * nb.stature, 1e-9);
  std::printf("  strides after the ghost: legs split on %d of 25 frames, %d without the prior\n",
              splits(with), splits(without));
  EXPECT_GE(splits(with), 15);
  EXPECT_EQ(splits(without), 0);
  // A crotch that is seen is kept: the prior does not replace it.
  TrackerOptions o;
  o.crotch_prior_ratio = ratio;
  o.leg_length_quantile = 0;
  Tracker seen(o);
  Tracker plain(fixed_legs());
  const double measured = run(plain, g, 35, stepping_legs_apart).back().body.crotch_drop;
  ASSERT_GT(measured, 0);
  EXPECT_EQ(run(seen, g, 35, stepping_legs_apart).back().body.crotch_drop, measured);
}

// A track lost on frame 35 (no skin seen), the body posed by pose_at on
// every frame; frame `empty` (if >= 0) an empty room instead. The poses go
// to *truth when given.
std::vector<PoseResult> lost_then(Tracker& tracker, const GridSpec& g, int frames, int empty,
                                  const std::function<BodyPose(int)>& pose_at,
                                  std::vector<BodyPose>* truth = nullptr) {
  Frame f;
  std::vector<PoseResult> rs;
  for (int i = 0; i < frames; ++i) {
    VoxeliseOptions vox;
    if (i == 35) vox = {false, false, false};  // no skin: the track is lost
    const BodyPose pose = pose_at(i);
    if (i == empty) {
      f.sets.hull.clear();
      f.sets.surface.clear();
      f.sets.skin.clear();
    } else {
      voxelise_body(pose, g, f.sets, vox);
    }
    if (truth != nullptr) truth->push_back(pose);
    rs.push_back(tracker.update(f.input(g, i)));
  }
  return rs;
}

TEST(Tracker, WaitsForAKnownBodyCrouchingToStandUp) {
  // A body measured standing (1.75 m), lost on a frame without skin, then
  // seen 1.2 m tall for 15 frames (crouching, as far as the hull's height
  // tells: below warm_reinit_upright_below), then standing again. A cold initialisation on the
  // short frames would measure a new, short body and keep it; with reinit_height_ratio the tracker
  // waits, and takes the measured body again once it stands.
  const GridSpec g = GridSpec::default_volume(64);
  const auto go = [&](const TrackerOptions& o, bool empty_room) {
    Tracker tracker(o);
    // Frames 36-51 short; with empty_room, frame 36 empty.
    return lost_then(tracker, g, 60, empty_room ? 36 : -1, [](int i) {
      PuppetParams p;
      if (i >= 36 && i < 52) p.height = 1.2;
      return puppet_pose(p);
    });
  };
  const TrackerOptions d;
  const auto rs = go(d, false);
  for (int i = 0; i < 35; ++i) ASSERT_EQ(rs[i].state, TrackState::kTracking) << i;
  ASSERT_NE(rs[35].state, TrackState::kTracking);
  const double measured = rs[34].body.stature;
  for (int i = 36; i < 52; ++i) {
    EXPECT_EQ(rs[i].state, TrackState::kLost) << i;
    EXPECT_NE(std::string(rs[i].reason).find("crouching"), std::string::npos) << rs[i].reason;
  }
  EXPECT_EQ(rs[52].state, TrackState::kTracking) << rs[52].reason;
  EXPECT_TRUE(rs[52].warm_init);
  EXPECT_EQ(rs.back().body.stature, measured);
  // Off: the short frames start a new, short body, kept when it stands.
  TrackerOptions off;
  off.reinit_height_ratio = 0;
  const auto ro = go(off, false);
  EXPECT_EQ(ro[36].state, TrackState::kTracking) << ro[36].reason;
  EXPECT_LT(ro[51].body.stature, 0.9 * measured);
  // An empty room between: whoever comes in may be shorter.
  const auto re = go(d, true);
  EXPECT_EQ(re[37].state, TrackState::kTracking) << re[37].reason;
  EXPECT_LT(re[37].body.stature, 0.9 * measured);
  // Nor does it wait for ever: reinit_wait_frames after the loss.
  TrackerOptions brief;
  brief.reinit_wait_frames = 5;
  const auto rb = go(brief, false);
  int first = -1;
  for (int i = 36; i < 52 && first < 0; ++i) first = rb[i].state == TrackState::kTracking ? i : -1;
  EXPECT_GT(first, 36);
  EXPECT_LE(first, 41);
}

// The puppet's trunk, head and arms turned forward about the hips' centre
// (bowing: the legs stay upright).
BodyPose bowed(const BodyPose& pose, double angle) {
  BodyPose b = pose;
  const Eigen::Vector3d c = 0.5 * (b.joints[idx(Joint::kHipL)] + b.joints[idx(Joint::kHipR)]);
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitY()).matrix();
  const auto bow = [&](Eigen::Vector3d& q) { q = c + turn * (q - c); };
  for (Joint k : {Joint::kHeadTop, Joint::kNeck, Joint::kShoulderL, Joint::kShoulderR,
                  Joint::kElbowL, Joint::kElbowR, Joint::kHandL, Joint::kHandR}) {
    bow(b.joints[idx(k)]);
  }
  for (Eigen::Vector3d* q : {&b.wrist_l, &b.wrist_r, &b.finger_l, &b.finger_r, &b.chest}) bow(*q);
  b.head_forward = turn * b.head_forward;
  return b;
}

// The puppet squatting drop lower, the trunk upright: everything above the
// knees lowered, the knees and feet moved forward to keep the thighs'
// length (the calves upright, the feet on the floor).
BodyPose squatting(const BodyPose& pose, double drop) {
  BodyPose b = pose;
  const Eigen::Vector3d down(0, 0, -drop);
  for (int k = 0; k < kNumJoints; ++k) {
    const auto j = static_cast<Joint>(k);
    if (j != Joint::kKneeL && j != Joint::kKneeR && j != Joint::kFootL && j != Joint::kFootR) {
      b.joints[static_cast<std::size_t>(k)] += down;
    }
  }
  for (Eigen::Vector3d* q : {&b.wrist_l, &b.wrist_r, &b.finger_l, &b.finger_r, &b.chest})
    *q += down;
  for (int s = 0; s < 2; ++s) {
    const Joint hip = s == 0 ? Joint::kHipL : Joint::kHipR;
    const Joint knee = s == 0 ? Joint::kKneeL : Joint::kKneeR;
    const Joint foot = s == 0 ? Joint::kFootL : Joint::kFootR;
    const double thigh = (pose.joints[idx(knee)] - pose.joints[idx(hip)]).norm();
    Eigen::Vector3d& h = b.joints[idx(hip)];
    Eigen::Vector3d& kn = b.joints[idx(knee)];
    const double rise = h.z() - kn.z();
    const Eigen::Vector3d ahead(
        h.x() + std::sqrt(std::max(0.0, thigh * thigh - rise * rise)) - kn.x(), h.y() - kn.y(), 0);
    kn += ahead;
    b.joints[idx(foot)] += ahead;
    (s == 0 ? b.toe_l : b.toe_r) += ahead;
  }
  return b;
}

TEST(Tracker, InitialisesAgainAKnownBodyKneelingUprightButNotBentOver) {
  // A body measured standing (1.75 m), lost on a frame without skin, then
  // squatting 0.3 m lower for 10 frames (0.83 of its height: as a kneel or
  // a lunge), upright: the track resumes at once with the measured body
  // (warm_reinit_upright_below), every frame within 5 cm on the mean. Bowed forward 50 deg to about
  // the same height, it waits (warm_reinit_upright_tilt), and so does the
  // upright one with the option off (a cold initialisation would measure a
  // new, short body). Not after an empty room.
  const GridSpec g = GridSpec::default_volume(64);
  std::vector<BodyPose> truth;
  const auto go = [&](const TrackerOptions& o, bool bow, bool empty_room = false) {
    truth.clear();
    Tracker tracker(o);
    return lost_then(
        tracker, g, 46, empty_room ? 35 : -1,
        [&](int i) {
          const BodyPose pose = puppet_pose(PuppetParams{});
          return i > 35 ? (bow ? bowed(pose, 0.87) : squatting(pose, 0.3)) : pose;
        },
        &truth);
  };
  const TrackerOptions d;
  const auto rs = go(d, false);
  for (int i = 0; i < 35; ++i) ASSERT_EQ(rs[i].state, TrackState::kTracking) << i;
  ASSERT_NE(rs[35].state, TrackState::kTracking);
  const double measured = rs[34].body.stature;
  ASSERT_EQ(rs[36].state, TrackState::kTracking) << rs[36].reason;
  EXPECT_TRUE(rs[36].warm_init);
  for (int i = 36; i < 46; ++i) {
    EXPECT_EQ(rs[i].state, TrackState::kTracking) << i << " " << rs[i].reason;
    EXPECT_EQ(rs[i].body.stature, measured) << i;
    EXPECT_LT(mean_error(rs[i], truth[i]), 0.05) << i << " " << describe(rs[i], truth[i]);
  }
  const auto rb = go(d, true);
  for (int i = 36; i < 46; ++i) {
    EXPECT_NE(rb[i].state, TrackState::kTracking) << i;
    EXPECT_NE(std::string(rb[i].reason).find("not upright"), std::string::npos)
        << i << " " << rb[i].reason;
  }
  // After an empty room whoever comes in may be someone else: no warm
  // initialisation below the usual band.
  const auto re = go(d, false, true);
  for (int i = 36; i < 46; ++i) EXPECT_FALSE(re[i].warm_init) << i;
  TrackerOptions off;
  off.warm_reinit_upright_below = 0;
  const auto ro = go(off, false);
  for (int i = 36; i < 46; ++i) {
    EXPECT_NE(ro[i].state, TrackState::kTracking) << i;
    EXPECT_NE(std::string(ro[i].reason).find("crouching"), std::string::npos) << ro[i].reason;
  }
}

TEST(Tracker, InitialisesOnTheFaceBesideAHandRaisedAsHigh) {
  // The right hand raised beside the head, its centre 2 cm above the top of
  // the head: the paper's top-most skin component is the hand, whose head
  // sphere the hull does not fill, so the paper's initialisation waits for
  // as long as the hand stays up. The face is the largest of the components
  // whose top lies within init_face_margin of the highest.
  const GridSpec g = GridSpec::default_volume(128);
  PuppetParams p;
  p.arm_abduction = {0.2, 2.2};
  p.elbow_flexion = {0.3, 0.6};
  const BodyPose pose = puppet_pose(p);
  Frame f;
  voxelise_body(pose, g, f.sets);
  const Eigen::Vector3d& hand = pose.joints[idx(Joint::kHandR)];
  const Eigen::Vector3d& head = pose.joints[idx(Joint::kHeadTop)];
  ASSERT_GT(hand.z(), head.z());
  ASSERT_LT(hand.z(), head.z() + 0.05);
  Tracker tracker;
  const PoseResult r = tracker.update(f.input(g, 0));
  ASSERT_EQ(r.state, TrackState::kTracking) << describe(r, pose);
  for (int k = 0; k < kNumJoints; ++k) {
    EXPECT_LT(joint_error(r, pose, k), 0.06)
        << kJointNames[static_cast<std::size_t>(k)] << " " << describe(r, pose);
  }
  TrackerOptions paper;
  paper.init_face_margin = 0;
  Tracker top_most(paper);
  const PoseResult rp = top_most.update(f.input(g, 0));
  EXPECT_NE(rp.state, TrackState::kTracking);
  EXPECT_NE(std::string(rp.reason).find("not a head"), std::string::npos) << rp.reason;
}

TEST(Tracker, InitialisesAKnownBodyStandingOnOneLeg) {
  // A known body (measured before: the body pass, or a track lost and
  // resumed) standing on one leg, the other raised straight forward: one
  // foot component below L_stat / 8, which a first initialisation refuses.
  // With warm_init_leg_components the feet come from the legs' two
  // components below the crotch, and the track starts on the first frame.
  const GridSpec g = GridSpec::default_volume(128);
  Tracker measure(fixed_legs());
  const PoseResult done = run(measure, g, 35, stepping_legs_apart).back();
  ASSERT_EQ(done.state, TrackState::kTracking);
  ASSERT_GT(done.body.crotch_drop, 0);
  const auto one_leg = [](int i) {
    PuppetParams p;
    p.hip_flexion = {0.8 + 0.02 * i, 0};  // the left leg raised, its foot 0.35 m up
    return p;
  };
  const auto go = [&](bool legs, std::vector<BodyPose>& truth) {
    TrackerOptions o = fixed_legs();
    o.warm_init_leg_components = legs;
    Tracker t(o);
    t.set_known_body(done.body);
    return run(t, g, 10, one_leg, &truth);
  };
  std::vector<BodyPose> truth, truth_off;
  const auto with = go(true, truth);
  const auto without = go(false, truth_off);
  ASSERT_EQ(with.front().state, TrackState::kTracking) << with.front().reason;
  EXPECT_TRUE(with.front().warm_init);
  for (std::size_t i = 0; i < with.size(); ++i) {
    ASSERT_EQ(with[i].state, TrackState::kTracking) << i << " " << with[i].reason;
    EXPECT_EQ(legs_off(with[i], truth[i]), 0) << i << " " << describe(with[i], truth[i]);
  }
  for (const PoseResult& r : without) {
    EXPECT_EQ(r.state, TrackState::kInit);
    EXPECT_NE(std::string(r.reason).find("feet joined"), std::string::npos) << r.reason;
  }
  // A folded leg (the thigh raised level, the calf tucked under it) is not
  // about straight (warm_init_leg_reach): a straight guess through its far
  // end would start the knee on the wrong side. The folded-leg search
  // (warm_init_folded_fit) places its knee and foot; without it, it waits.
  const auto folded_leg = [](int) {
    PuppetParams p;
    p.hip_flexion = {1.5, 0};
    p.knee_flexion = {2.2, 0};
    return p;
  };
  const auto fold = [&](double fit, std::vector<BodyPose>& poses) {
    TrackerOptions o = fixed_legs();
    o.warm_init_folded_fit = fit;
    Tracker t(o);
    t.set_known_body(done.body);
    return run(t, g, 3, folded_leg, &poses);
  };
  std::vector<BodyPose> truth_fold, truth_wait;
  const auto rf = fold(TrackerOptions{}.warm_init_folded_fit, truth_fold);
  for (std::size_t i = 0; i < rf.size(); ++i) {
    ASSERT_EQ(rf[i].state, TrackState::kTracking) << i << " " << rf[i].reason;
    EXPECT_EQ(legs_off(rf[i], truth_fold[i]), 0) << i << " " << describe(rf[i], truth_fold[i]);
  }
  for (const PoseResult& r : fold(0, truth_wait)) {
    EXPECT_EQ(r.state, TrackState::kInit) << r.reason;
  }
}

// The left leg's thigh and calf at the body's lengths (a leg the
// folded-leg search placed keeps them).
void expect_left_leg_lengths(const PoseResult& r, std::size_t frame) {
  const auto& j = r.joints;
  EXPECT_NEAR((j[idx(Joint::kKneeL)] - j[idx(Joint::kHipL)]).norm(), r.body.thigh, 1e-6) << frame;
  EXPECT_NEAR((j[idx(Joint::kFootL)] - j[idx(Joint::kKneeL)]).norm(), r.body.calf, 1e-6) << frame;
}

TEST(Tracker, TracksAFoldedLeg) {
  // Standing on the right leg, the left one raised and folded (the thigh
  // level, the calf tucked under it: a passe) over 8 frames, then held. The
  // folded leg's component below the crotch reaches less than
  // warm_init_leg_reach of the leg: its knee and foot come from the
  // folded-leg search (folded_leg_fit), never on the standing frames.
  const GridSpec g = GridSpec::default_volume(128);
  const auto script = [](int i) {
    PuppetParams p = stepping_legs_apart(i);
    if (i < 35) return p;
    const double t = std::min(1.0, (i - 35) / 8.0);
    p.hip_flexion = {1.5 * t, 0};
    p.knee_flexion = {2.4 * t, 0};
    return p;
  };
  const auto go = [&](bool fit, int& folded, int& held_off) {
    TrackerOptions o = fixed_legs();
    o.folded_leg_fit = fit;
    Tracker tracker(o);
    std::vector<BodyPose> truth;
    const auto rs = run(tracker, g, 55, script, &truth);
    folded = 0;
    held_off = 0;
    for (std::size_t i = 0; i < rs.size(); ++i) {
      if (i < 35) {
        EXPECT_EQ(rs[i].legs_folded, 0) << i;
        continue;
      }
      EXPECT_EQ(rs[i].state, TrackState::kTracking) << i << " " << rs[i].reason;
      folded += rs[i].legs_folded;
      // Bone lengths kept: the thigh and calf at the body's lengths.
      if (rs[i].legs_folded > 0) expect_left_leg_lengths(rs[i], i);
      if (i < 43) continue;
      // The knee at L_thigh from the hips' prior, which lies 7-8 cm off
      // the puppet's hip here: within 12 cm.
      for (Joint k : {Joint::kKneeL, Joint::kFootL}) {
        held_off += joint_error(rs[i], truth[i], idx(k)) > 0.12 ? 1 : 0;
      }
    }
  };
  int folded_on = 0, off_on = 0, folded_off = 0, off_off = 0;
  go(true, folded_on, off_on);
  go(false, folded_off, off_off);
  EXPECT_GE(folded_on, 10);
  EXPECT_EQ(off_on, 0);
  EXPECT_EQ(folded_off, 0);
  std::fprintf(stderr,
               "folded leg held: %d of 24 estimates off by > 12 cm with the search, %d without\n",
               off_on, off_off);
}

TEST(Tracker, TracksAFoldedLegWhoseFootTouchesTheStandingLeg) {
  // A passe with the toes against the standing leg: standing on the right
  // leg (drawn in under the body), the left thigh raised and the calf
  // tucked back until the foot touches the right thigh. The legs below the
  // crotch are one component, so the folded-leg search on the components
  // does not run; the usual fit takes the calf set's axis along the raised
  // thigh and hangs the hip far from the pelvis frame's. With
  // folded_leg_hip_shift the leg takes the search over all the legs' voxels.
  const GridSpec g = GridSpec::default_volume(128);
  const auto script = [](int i) {
    PuppetParams p = stepping_legs_apart(i);
    if (i < 35) return p;
    const double t = std::min(1.0, (i - 35) / 8.0);
    p.hip_flexion = {1.2 * t, 0};
    p.hip_abduction = {0.08 - 0.18 * t, 0.08 - 0.23 * t};
    p.knee_flexion = {2.2 * t, 0};
    return p;
  };
  struct Count {
    int folded = 0, split = 0, off = 0;
  };
  const auto go = [&](double shift) {
    TrackerOptions o = fixed_legs();
    o.folded_leg_hip_shift = shift;
    Tracker tracker(o);
    std::vector<BodyPose> truth;
    const auto rs = run(tracker, g, 55, script, &truth);
    Count c;
    for (std::size_t i = 35; i < rs.size(); ++i) {
      EXPECT_EQ(rs[i].state, TrackState::kTracking) << i << " " << rs[i].reason;
      c.folded += rs[i].legs_folded;
      if (i < 43) continue;
      c.split += rs[i].legs_split ? 1 : 0;
      // The hips' prior lies 7 cm off the puppet's hip (see TracksAFoldedLeg).
      for (Joint k : {Joint::kKneeL, Joint::kFootL}) {
        c.off += joint_error(rs[i], truth[i], idx(k)) > 0.12 ? 1 : 0;
      }
      if (rs[i].legs_folded > 0) expect_left_leg_lengths(rs[i], i);
    }
    return c;
  };
  const Count on = go(TrackerOptions{}.folded_leg_hip_shift);
  const Count off = go(0);
  // One component below the crotch on every held frame, so only the
  // displaced hip starts the search.
  EXPECT_EQ(on.split, 0);
  EXPECT_EQ(off.split, 0);
  EXPECT_EQ(off.folded, 0);
  EXPECT_GE(on.folded, 1);
  // Without it the usual fit loses the folded leg for good (knee 0.5 m off).
  EXPECT_GE(off.off, 18);
  EXPECT_LE(on.off, 6);
  std::fprintf(stderr,
               "foot against the standing leg, held: %d of 24 knee and foot estimates off by > 12 "
               "cm with folded_leg_hip_shift, %d without\n",
               on.off, off.off);
}

TEST(Tracker, SplitsTheLegsByTheirSegmentsWhenAnArmHidesTheUpperThighs) {
  // Running strides with the arms hanging against the thighs: each arm's
  // component (V_arm, within L/2 of B) takes the upper thigh it touches, so
  // the legs' components below the crotch have no upper thighs to tell their
  // sides. Each component then goes to the leg whose segments are nearer most
  // of its voxels (legs_split_vote); without that the strides are mapped voxel
  // by voxel and the calves swap.
  const GridSpec g = GridSpec::default_volume(128);
  const auto script = [](int i) {
    PuppetParams p;
    p.arm_abduction = {0, 0};
    if (i < 35) return p;  // standing while the body is measured
    const double ph = 1.0 * (i - 35);
    p.hip_flexion = {0.7 * std::sin(ph), -0.7 * std::sin(ph)};
    p.knee_flexion = {0.8 + 0.8 * std::sin(ph - 1.2), 0.8 - 0.8 * std::sin(ph - 1.2)};
    return p;
  };
  struct Count {
    int bad = 0, split = 0, tracked = 0;
  };
  const auto count = [&](bool vote) {
    TrackerOptions o;
    o.legs_split_vote = vote;
    Tracker tracker(o);
    std::vector<BodyPose> truth;
    const auto rs = run(tracker, g, 80, script, &truth);
    Count c;
    for (std::size_t i = 35; i < rs.size(); ++i) {
      c.tracked += rs[i].state == TrackState::kTracking ? 1 : 0;
      c.split += rs[i].legs_split ? 1 : 0;
      c.bad += legs_off(rs[i], truth[i]);
    }
    return c;
  };
  // Of 45 stride frames (180 knee and foot estimates): 16 estimates off by
  // more than 10 cm with the vote, 160 without it.
  const Count with = count(true);
  EXPECT_EQ(with.tracked, 45);
  EXPECT_GE(with.split, 35);
  EXPECT_LE(with.bad, 30);
  const Count without = count(false);
  EXPECT_LE(without.split, 5);
  EXPECT_GE(without.bad, 100);
}

TEST(Tracker, KeepsASwingingLegOffTheStanceLegBeforeTheCrotchIsMeasured) {
  // Running strides straight after initialisation, with no crotch measured
  // (so no split of the legs below it): each swinging calf moves 10-15 cm a
  // frame past the other leg. The previous segments moved on by half their
  // last motion (leg_prediction) keep each calf on its own side; the
  // paper's previous segments lose them.
  const GridSpec g = GridSpec::default_volume(128);
  const auto script = [](int i) {
    PuppetParams p;
    p.hip_abduction = {0.03, 0.03};
    if (i < 2) return p;
    const double ph = 0.6 * (i - 2);  // about three strides a second
    p.hip_flexion = {0.6 * std::sin(ph), -0.6 * std::sin(ph)};
    p.knee_flexion = {0.5 * std::max(0.0, -std::cos(ph)), 0.5 * std::max(0.0, std::cos(ph))};
    return p;
  };
  const auto bad_legs = [&](double prediction, double reset) {
    TrackerOptions o;
    o.measure_crotch = false;
    o.leg_prediction = prediction;
    o.leg_reset_ratio = reset;
    Tracker tracker(o);
    std::vector<BodyPose> truth;
    const auto rs = run(tracker, g, 40, script, &truth);
    int bad = 0;
    for (std::size_t i = 2; i < rs.size(); ++i) {
      EXPECT_EQ(rs[i].state, TrackState::kTracking) << describe(rs[i], truth[i]);
      EXPECT_FALSE(rs[i].legs_split);
      bad += legs_off(rs[i], truth[i]);
    }
    return bad;
  };
  // Of 152 knee and foot estimates, 13-22 miss by more than 10 cm at the
  // deepest flexion with prediction 0.25-1 (the bent knee's place); without
  // it the calves swap and 85 miss (with the legs' reset off, which finds
  // swapped legs again: see the last check).
  const TrackerOptions d;
  EXPECT_LE(bad_legs(d.leg_prediction, d.leg_reset_ratio), 30);
  EXPECT_GE(bad_legs(0, 0), 50);
  // The reset alone finds the swapped calves again from the feet.
  EXPECT_LE(bad_legs(0, d.leg_reset_ratio), 40);
}

TEST(Tracker, FacingTurnsAtMostTheMaximumStepPerFrame) {
  // With a step limit below the turn rate the facing direction is held (a
  // larger turn is taken for a bad fit); the default limit follows it.
  const GridSpec g = GridSpec::default_volume(128);
  const auto script = [](int i) {
    PuppetParams p;
    p.yaw = ramp(i, 5, 25, 0.0, kPi / 2);  // 4.5 degrees per frame
    return p;
  };
  TrackerOptions slow;
  slow.facing_max_step = 0.03;
  Tracker held(slow);
  const auto rh = run(held, g, 30, script);
  Tracker tracker;
  const auto rd = run(tracker, g, 30, script);
  ASSERT_EQ(rd.back().state, TrackState::kTracking);
  EXPECT_GT(rd.back().back_to_front.y(), 0.9);  // facing +y after the quarter turn
  int fixes = 0;
  for (const PoseResult& r : rh) fixes += r.facing_fix != 0 ? 1 : 0;
  EXPECT_GT(fixes, 5);
  for (const PoseResult& r : rd) EXPECT_EQ(r.facing_fix, 0) << "frame " << r.frame;
}

TEST(Tracker, PlacesTheNeckAsFarBelowTheHeadCentreAsTheCrownIsAboveIt) {
  // A long head segment (Head joint to its End Site 0.095 of the height, as
  // the studio's daz skeleton's; the puppet's default is 0.065, the mb
  // skeletons' 0.053-0.072): the head's hull is as long, and the Head joint
  // (B) lies as far below its middle as the crown lies above it. The median
  // of the crown's height over the refine frames places B from the head
  // centre (body.neck_drop); the fixed head_joint_ratio leaves it 3 cm high.
  const GridSpec g = GridSpec::default_volume(128);
  const auto script = [](int i) {
    PuppetParams p = stepping_legs_apart(i);
    p.head_length = 0.095;
    return p;
  };
  const auto neck_error = [&](const TrackerOptions& o, double* drop) {
    Tracker tracker(o);
    std::vector<BodyPose> truth;
    const auto rs = run(tracker, g, 35, script, &truth);
    EXPECT_EQ(rs.back().state, TrackState::kTracking) << describe(rs.back(), truth.back());
    *drop = rs.back().body.neck_drop;
    return joint_error(rs.back(), truth.back(), idx(Joint::kNeck));
  };
  double drop = 0;
  const double crown = neck_error(TrackerOptions{}, &drop);
  TrackerOptions fixed;
  fixed.neck_crown_margin_ratio = -1;
  double none = 0;
  const double ratio = neck_error(fixed, &none);
  std::printf("  neck error: from the crown %.3f m (neck_drop %.3f m), fixed ratio %.3f m\n", crown,
              drop, ratio);
  EXPECT_GT(drop, 0);
  EXPECT_EQ(none, 0);
  EXPECT_LT(crown, 0.015);
  EXPECT_GT(ratio, 0.025);
}

TEST(Tracker, TakesTheHeadingFromTheFacesCentroidWhenTheFaceLooksDown) {
  // The face nods down by 1.2 rad (chin to chest, as held-out
  // biovision/10_01 watching the ball) while the body turns a quarter turn
  // (3 degrees per frame): the face shell's normal lies within 0.5 rad of
  // the head axis (on the studio's hulls what little of it lies across the
  // axis points anywhere: 60-140 degrees off there), so the face's heading
  // comes from its centroid's offset, which follows the turn. Upright, the
  // shell's normal gives it. (The torso's depth axis is off: the arms at the
  // puppet's sides make its round trunk wider than deep and give the
  // heading themselves; biovision's spread ratio was 1.05-1.15.)
  const GridSpec g = GridSpec::default_volume(128);
  const auto script = [](int i) {
    PuppetParams p;
    p.head_nod = ramp(i, 5, 15, 0.0, 1.2);
    p.yaw = ramp(i, 20, 50, 0.0, kPi / 2);
    return p;
  };
  TrackerOptions o;
  o.torso_depth_axis = false;
  const auto centroid_frames = [&](const TrackerOptions& opts, double* worst) {
    Tracker tracker(opts);
    std::vector<int> frames;
    *worst = 0;
    for (const PoseResult& r : run(tracker, g, 60, script)) {
      EXPECT_EQ(r.state, TrackState::kTracking) << "frame " << r.frame << ": " << r.reason;
      if (r.face_centroid) frames.push_back(r.frame);
      const double yaw = script(r.frame).yaw;
      const Eigen::Vector2d truth(std::cos(yaw), std::sin(yaw));
      const Eigen::Vector2d est = r.back_to_front.head<2>().normalized();
      *worst = std::max(*worst, std::acos(std::clamp(truth.dot(est), -1.0, 1.0)));
    }
    return frames;
  };
  double worst = 0;
  const std::vector<int> frames = centroid_frames(o, &worst);
  std::printf("  %zu frames' heading from the face centroid; worst heading error %.3f rad\n",
              frames.size(), worst);
  EXPECT_LT(worst, 0.1);
  ASSERT_FALSE(frames.empty());
  EXPECT_GE(frames.front(), 5);                    // not while upright
  EXPECT_GE(static_cast<int>(frames.size()), 40);  // the nod and the whole turn after it
  o.face_normal_min_tilt = 0;
  EXPECT_TRUE(centroid_frames(o, &worst).empty());
}

TEST(TrackerOptions, SetByName) {
  TrackerOptions o;
  set_tracker_option(o, "pelvis_ratio=0.3");
  EXPECT_DOUBLE_EQ(o.pelvis_ratio, 0.3);
  set_tracker_option(o, "elbow_candidates=12");
  EXPECT_EQ(o.elbow_candidates, 12);
  set_tracker_option(o, "measure_shoulders=0");
  EXPECT_FALSE(o.measure_shoulders);
  set_tracker_option(o, "measure_shoulders=true");
  EXPECT_TRUE(o.measure_shoulders);
  set_tracker_option(o, "measure_shoulders=false");
  EXPECT_FALSE(o.measure_shoulders);
  for (const char* bad : {"pelvis_ratio", "no_such_option=1", "pelvis_ratio=abc",
                          "pelvis_ratio=0.3x", "elbow_candidates=1.5", "measure_shoulders=2",
                          "measure_shoulders=yes", "pelvis_ratio=true", "pelvis_ratio=inf", "=1"}) {
    try {
      set_tracker_option(o, bad);
      FAIL() << bad << ": no error";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("tracker option"), std::string::npos) << e.what();
    }
  }
  const auto names = tracker_option_names();
  EXPECT_TRUE(std::is_sorted(names.begin(), names.end()));
  EXPECT_NE(std::find(names.begin(), names.end(), "facing_max_step"), names.end());
}

TEST(TrackerOptions, CheckNamesTheBadField) {
  TrackerOptions o;
  o.epsilon_head = 0;
  try {
    o.check();
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("epsilon_head"), std::string::npos) << e.what();
  }
  o = {};
  o.torso_radius_ratio = -1;
  EXPECT_THROW(Tracker{o}, Error);
  for (auto bad : {+[](TrackerOptions& x) { x.min_skin_area = -1; },
                   +[](TrackerOptions& x) { x.elbow_candidates = -1; },
                   +[](TrackerOptions& x) { x.reach_slack = 0; },
                   +[](TrackerOptions& x) { x.head_axis_max_step = 0; },
                   +[](TrackerOptions& x) { x.leg_reset_ratio = -1; },
                   +[](TrackerOptions& x) { x.leg_reset_ratio = 0.5; },
                   +[](TrackerOptions& x) { x.torso_section_ratio = 1; },
                   +[](TrackerOptions& x) { x.width_slab_bottom_ratio = 0.1; },
                   +[](TrackerOptions& x) { x.width_min_off = 1; },
                   +[](TrackerOptions& x) { x.width_mirror_margin = -0.1; },
                   +[](TrackerOptions& x) { x.width_recover_frames = -1; },
                   +[](TrackerOptions& x) { x.width_recover_step = 0; },
                   +[](TrackerOptions& x) { x.hip_forward_max_tilt = 0; },
                   +[](TrackerOptions& x) { x.hip_forward_slab_ratio = 0; },
                   +[](TrackerOptions& x) { x.hip_forward_max_ratio = 0.3; },
                   +[](TrackerOptions& x) { x.recover_perp = 1; },
                   +[](TrackerOptions& x) { x.face_normal_min_tilt = -0.1; },
                   +[](TrackerOptions& x) { x.face_normal_min_tilt = 2; },
                   +[](TrackerOptions& x) { x.warm_reinit_below = 0.5; },
                   +[](TrackerOptions& x) { x.warm_reinit_above = -0.01; },
                   +[](TrackerOptions& x) { x.foot_plant_footprint_rest = 1.5; },
                   +[](TrackerOptions& x) { x.hand_head_clearance = 0.9; },
                   +[](TrackerOptions& x) { x.face_normal_exit_tilt = 2; },
                   +[](TrackerOptions& x) { x.face_normal_min_share = 1.5; },
                   +[](TrackerOptions& x) { x.face_normal_share_decay = 1; },
                   +[](TrackerOptions& x) { x.warm_reinit_upright_below = 1; },
                   +[](TrackerOptions& x) { x.warm_reinit_upright_tilt = -0.1; },
                   +[](TrackerOptions& x) { x.shoulder_hung_wait_frames = -1; },
                   +[](TrackerOptions& x) { x.arm_min_frames = 0; }}) {
    o = {};
    bad(o);
    EXPECT_THROW(o.check(), Error);
  }
}

}  // namespace
}  // namespace hullcap

namespace hullcap {
namespace {

TEST(Tracker, PlantsAStillFootAndGivesUpItsFloorComponentWhenTheFeetMerge) {
  // Walking in place: the left foot stands still while the right leg swings
  // from behind it to in front and back (no crotch measured, so no split of
  // the legs below it).
  const GridSpec g = GridSpec::default_volume(128);
  const auto walk = [&](double abduction, double rate, double swing, double knee, int plant_frames,
                        int* planted) {
    const auto script = [=](int i) {
      PuppetParams p;
      p.hip_abduction = {0.0, abduction};
      if (i < 6) return p;
      const double ph = rate * (i - 6);
      p.hip_flexion = {0, swing * std::sin(ph)};
      p.knee_flexion = {0, knee * std::max(0.0, std::sin(ph))};
      return p;
    };
    TrackerOptions o = fixed_legs();
    o.measure_crotch = false;
    o.foot_plant_frames = plant_frames;
    Tracker tracker(o);
    std::vector<BodyPose> truth;
    const auto rs = run(tracker, g, 60, script, &truth);
    int bad = 0;
    *planted = 0;
    for (std::size_t i = 8; i < rs.size(); ++i) {
      EXPECT_EQ(rs[i].state, TrackState::kTracking) << describe(rs[i], truth[i]);
      bad += legs_off(rs[i], truth[i]);
      *planted += rs[i].feet_planted ? 1 : 0;
    }
    return bad;
  };
  const TrackerOptions d;
  int planted = 0;
  // Legs together: the still left foot is planted on nearly every frame
  // and its floor component given to it; every leg estimate within 10 cm.
  EXPECT_EQ(walk(0.0, 0.35, 0.55, 0.25, d.foot_plant_frames, &planted), 0);
  EXPECT_GE(planted, 40);
  // The swing crossing under the stance foot: their floor components merge
  // (the swinging toes reach the stance heel) and the merged component is
  // not given to the planted foot whole. Given whole, 33 estimates missed
  // (off: 14, with the merged components given up: 17).
  int unused = 0;
  const int off = walk(-0.15, 0.5, 0.5, 0.1, 0, &unused);
  EXPECT_LE(walk(-0.15, 0.5, 0.5, 0.1, d.foot_plant_frames, &planted), off + 6);
  EXPECT_GE(planted, 10);
}

}  // namespace
}  // namespace hullcap

namespace hullcap {
namespace {

TEST(Tracker, InitialisesWithTheFeetTogether) {
  // Standing with the feet side by side and touching: one foot component,
  // two feet wide, split at the pelvis's sagittal plane. The paper's
  // initialisation waits for two foot components.
  const GridSpec g = GridSpec::default_volume(128);
  PuppetParams p;
  p.hip_abduction = {-0.08, -0.08};
  const BodyPose pose = puppet_pose(p);
  Frame f;
  voxelise_body(pose, g, f.sets);
  TrackerOptions paper = fixed_legs();
  paper.joined_feet_width_ratio = 0;
  Tracker waits(paper);
  const PoseResult w = waits.update(f.input(g, 0));
  EXPECT_EQ(w.state, TrackState::kInit);
  EXPECT_STREQ(w.reason, "feet joined (initialisation needs two foot components)");
  Tracker tracker(fixed_legs());
  const PoseResult r = tracker.update(f.input(g, 0));
  ASSERT_EQ(r.state, TrackState::kTracking) << r.reason;
  for (Joint k : {Joint::kFootL, Joint::kFootR, Joint::kKneeL, Joint::kKneeR}) {
    EXPECT_LT(joint_error(r, pose, idx(k)), 0.05) << describe(r, pose);
  }
  // One foot on the floor (the other knee raised): one foot's width, not
  // split into two.
  PuppetParams one;
  one.hip_flexion = {0, 1.2};
  one.knee_flexion = {0, 1.4};
  Frame f1;
  voxelise_body(puppet_pose(one), g, f1.sets);
  Tracker stork(fixed_legs());
  const PoseResult s = stork.update(f1.input(g, 0));
  EXPECT_EQ(s.state, TrackState::kInit);
  EXPECT_STREQ(s.reason, "feet joined (initialisation needs two foot components)");
}

TEST(Tracker, InitialisesOnAHandSeenByOneSkinVoxel) {
  // Arms hanging at the sides on a coarse grid: the right hand shows one
  // skin voxel, below min_skin_area, and a stray skin voxel lies at the
  // right thigh's inner edge. The paper's initialisation waits for two hands.
  const GridSpec g = GridSpec::default_volume(128);
  PuppetParams p;
  p.arm_abduction = {0.15, 0.15};
  p.elbow_flexion = {0.1, 0.1};
  const BodyPose pose = puppet_pose(p);
  Frame f;
  voxelise_body(pose, g, f.sets);
  const Eigen::Vector3d hand_r = pose.joints[static_cast<std::size_t>(idx(Joint::kHandR))];
  std::vector<std::uint32_t> skin;
  std::uint32_t kept = 0;
  double nearest = 1e9;
  for (std::uint32_t v : f.sets.skin) {
    const Eigen::Vector3d c = g.centre(v);
    const double d = (c - hand_r).norm();
    if (d > 0.1) {
      skin.push_back(v);
    } else if (d < nearest) {
      nearest = d;
      kept = v;
    }
  }
  ASSERT_LT(nearest, 0.1);
  skin.push_back(kept);
  // The stray voxel: on the surface, 25 cm below the pelvis and 3 cm right
  // of the midline (the subject's right is -y), on the right hand's side.
  const Eigen::Vector3d pelvis = pose.joints[static_cast<std::size_t>(idx(Joint::kPelvis))];
  std::uint32_t stray = 0;
  double best = 1e9;
  for (std::uint32_t v : f.sets.surface) {
    const Eigen::Vector3d c = g.centre(v);
    const double d = (c - (pelvis + Eigen::Vector3d(0, -0.03, -0.25))).norm();
    if (d < best) {
      best = d;
      stray = v;
    }
  }
  skin.push_back(stray);
  std::sort(skin.begin(), skin.end());
  skin.erase(std::unique(skin.begin(), skin.end()), skin.end());
  f.sets.skin = skin;
  TrackerOptions paper = fixed_legs();
  paper.init_min_skin_component = 0;
  Tracker waits(paper);
  const PoseResult w = waits.update(f.input(g, 0));
  EXPECT_EQ(w.state, TrackState::kInit);
  EXPECT_STREQ(w.reason, "one hand blob (initialisation needs two distinct hands)");
  Tracker tracker(fixed_legs());
  const PoseResult r = tracker.update(f.input(g, 0));
  ASSERT_EQ(r.state, TrackState::kTracking) << r.reason;
  EXPECT_LT(joint_error(r, pose, idx(Joint::kHandR)), 0.05) << describe(r, pose);
  EXPECT_LT(joint_error(r, pose, idx(Joint::kHandL)), 0.05) << describe(r, pose);
}

}  // namespace
}  // namespace hullcap

namespace hullcap {
namespace {

TEST(Tracker, FlagsASecondPersonAndResumesWhenTheyLeave) {
  // A tracked person stands at x = -0.45 m; a second one walks in through
  // +x, stands beside them and walks out again. The tracker must not crash,
  // every frame not tracking says why, and the first person is tracked
  // again once alone.
  const GridSpec g = GridSpec::default_volume(128);
  Tracker tracker;
  Frame f;
  SyntheticSets other;
  std::vector<std::uint32_t> merged;
  PuppetParams a;
  a.position = {-0.45, 0.0};
  const BodyPose pa = puppet_pose(a);
  std::vector<PoseResult> rs;
  for (int i = 0; i < 110; ++i) {
    voxelise_body(pa, g, f.sets);
    if (i >= 40 && i < 90) {
      PuppetParams b;
      const double x = i < 60 ? ramp(i, 40, 60, 1.4, 0.45) : ramp(i, 70, 90, 0.45, 1.4);
      b.position = {x, 0.0};
      b.yaw = kPi;
      voxelise_body(puppet_pose(b), g, other);
      auto& words = f.sets.hull.words();
      for (std::size_t w = 0; w < words.size(); ++w) words[w] |= other.hull.words()[w];
      for (auto [mine, theirs] :
           {std::pair{&f.sets.surface, &other.surface}, std::pair{&f.sets.skin, &other.skin}}) {
        merged.clear();
        std::set_union(mine->begin(), mine->end(), theirs->begin(), theirs->end(),
                       std::back_inserter(merged));
        *mine = merged;
      }
    }
    rs.push_back(tracker.update(f.input(g, i)));
  }
  int flagged = 0;
  for (std::size_t i = 0; i < rs.size(); ++i) {
    const PoseResult& r = rs[i];
    if (r.state != TrackState::kTracking) {
      EXPECT_STRNE(r.reason, "") << i;
    } else {
      // A tracked frame is the first person's, never a mix of the two.
      EXPECT_LT(mean_error(r, pa), 0.06) << i << " " << describe(r, pa);
    }
    flagged += std::string_view(r.reason) == "two people in the volume (a second body)" ? 1 : 0;
  }
  // Flagged while both stand in the volume (frames 51-79 here).
  EXPECT_GE(flagged, 20);
  EXPECT_EQ(rs[30].state, TrackState::kTracking);
  EXPECT_EQ(rs.back().state, TrackState::kTracking);
  EXPECT_LT(mean_error(rs.back(), pa), 0.06);
}

TEST(Tracker, MeasuresTheArmsReachWithinTheAnthropometricRange) {
  // A puppet with a short upper arm and a long forearm (the daz clips'
  // proportions: 0.17 h and 0.19 h to the hand's centre, against the fixed
  // ratios' 0.19 / 0.14 L) bends its arms over the refine frames. The
  // measured pair must reach as far as its arms (the sum is what the hull
  // tells); each length stays within the candidates' anthropometric range.
  const GridSpec g = GridSpec::default_volume(128);
  Tracker tracker(puppet_shoulders());
  PuppetParams p;
  p.upper_arm = 0.17;
  p.forearm = 0.16;
  const auto bend = [&](int i) {
    PuppetParams q = p;
    q.arm_abduction = {0.35, 0.35};
    q.arm_flexion = {ramp(i, 0, 30, 0.0, 0.4), ramp(i, 0, 30, 0.0, 0.4)};
    q.elbow_flexion = {ramp(i, 0, 30, 0.3, 1.0), ramp(i, 0, 30, 0.3, 1.0)};
    return q;
  };
  const auto rs = run(tracker, g, 40, bend);
  ASSERT_EQ(rs.back().state, TrackState::kTracking) << rs.back().reason;
  const auto& b = rs.back().body;
  const double reach = (p.upper_arm + p.forearm + 0.03) * p.height;
  EXPECT_NEAR(b.arm + b.hand_to_elbow, reach, 0.02)
      << "arm " << b.arm << " hand_to_elbow " << b.hand_to_elbow;
  EXPECT_GE(b.arm, 0.17 * b.stature - 1e-9);
  EXPECT_LE(b.arm, 0.21 * b.stature + 1e-9);
  EXPECT_GE(b.hand_to_elbow, 0.12 * b.stature - 1e-9);
  EXPECT_LE(b.hand_to_elbow, 0.20 * b.stature + 1e-9);
  // The fixed ratios fall short of this puppet's reach.
  TrackerOptions fixed = puppet_shoulders();
  fixed.measure_arms = false;
  Tracker unmeasured(fixed);
  const auto ru = run(unmeasured, g, 40, bend);
  EXPECT_GT(std::abs(ru.back().body.arm + ru.back().body.hand_to_elbow - reach), 0.02);
}

TEST(Tracker, MeasuresTheArmsFromTheFirstRefineFrame) {
  // A live track has no body pass: its first frames use the body as far as
  // it is measured. The arm pair scored on the first refine frame replaces
  // the fixed ratios at once (arm_min_frames 1), rather than after ten
  // frames of them (single-pass report clips 36.57 -> 35.87 mm; the daz
  // clips' forearms are 0.19 L to the hand against the fixed 0.14).
  const GridSpec g = GridSpec::default_volume(128);
  PuppetParams p;
  p.upper_arm = 0.17;
  p.forearm = 0.16;
  p.arm_abduction = {0.35, 0.35};
  p.arm_flexion = {0.4, 0.4};
  p.elbow_flexion = {1.0, 1.0};
  const double reach = (p.upper_arm + p.forearm + 0.03) * p.height;
  const auto early_reach = [&](const TrackerOptions& o) {
    Tracker tracker(o);
    const auto rs = run(tracker, g, 12, [&](int) { return p; });
    for (const PoseResult& r : rs) {
      if (r.state == TrackState::kTracking && r.body_frames >= 2) {
        return r.body.arm + r.body.hand_to_elbow;
      }
    }
    ADD_FAILURE() << "no second refine frame";
    return 0.0;
  };
  // On the second refine frame, 2 cm nearer the puppet's reach than the
  // fixed ratios' (a single frame's pair is coarse: its reach is 2 cm short).
  const double measured = early_reach(puppet_shoulders());
  TrackerOptions late = puppet_shoulders();
  late.arm_min_frames = 10;
  const double fixed = early_reach(late);
  EXPECT_LT(std::abs(measured - reach) + 0.02, std::abs(fixed - reach))
      << "measured " << measured << " fixed " << fixed << " puppet " << reach;
}

TEST(Tracker, MeasuresTheArmPairsAtTheShouldersWidthMeasuredOverTheSameFrames) {
  // The track starts with the arms held out and bent forward, as daz/05_14's
  // does: the hull's width at shoulder height runs out along the upper arms,
  // so the shoulders' half width reads wide until the arms come down to hang
  // for the rest of the refine frames. The arm pairs are scored on all of
  // them, about shoulders at the width measured over those same frames: the
  // pair is the one a tracker told that width from the start measures.
  // Scored about each frame's width so far, the first frames' wide shoulders
  // lay nearer the hands (daz/05_14: 11 cm, a 0.12 L forearm against 0.19).
  const GridSpec g = GridSpec::default_volume(128);
  PuppetParams p;
  p.upper_arm = 0.17;
  p.forearm = 0.16;
  const auto script = [&](int i) {
    PuppetParams q = p;
    q.arm_abduction = {ramp(i, 12, 18, 0.8, 0.2), ramp(i, 12, 18, 0.8, 0.2)};
    q.arm_flexion = {ramp(i, 12, 18, 0.5, 0.3), ramp(i, 12, 18, 0.5, 0.3)};
    q.elbow_flexion = {1.0, 1.0};
    return q;
  };
  Tracker measured(puppet_shoulders());
  const auto rs = run(measured, g, 40, script);
  ASSERT_EQ(rs.back().state, TrackState::kTracking) << rs.back().reason;
  const Anthropometry& b = rs.back().body;
  // The first frames read the shoulders wider than the last.
  EXPECT_GT(rs[10].body.shoulder_half_width, b.shoulder_half_width + 0.02 * b.stature);
  TrackerOptions o = puppet_shoulders();
  o.measure_shoulders = false;
  o.shoulder_half_width_ratio = b.shoulder_half_width / b.stature;
  Tracker told(o);
  const auto rt = run(told, g, 40, script);
  ASSERT_EQ(rt.back().state, TrackState::kTracking) << rt.back().reason;
  EXPECT_NEAR(rt.back().body.shoulder_half_width, b.shoulder_half_width, 1e-9);
  EXPECT_NEAR(rt.back().body.arm, b.arm, 1e-9);
  EXPECT_NEAR(rt.back().body.hand_to_elbow, b.hand_to_elbow, 1e-9);
}

TEST(Tracker, MeasuresTheShouldersOnceArmsHeldOutThroughTheRefineFramesComeDown) {
  // The arms stay held out and bent forward through all the refine frames
  // (a performer waving at the start): no frame shows a hung arm, so the
  // half width read at the end of them runs out along the upper arms. The
  // tracked frames after them go on looking for hung arms; once the arms
  // come down the width is set again from those, as a track whose refine
  // frames saw the arms hang measures it, and only then is the body final.
  const GridSpec g = GridSpec::default_volume(128);
  PuppetParams p;
  const auto script = [&](int i) {
    PuppetParams q = p;
    q.arm_abduction = {ramp(i, 40, 46, 0.8, 0.2), ramp(i, 40, 46, 0.8, 0.2)};
    q.arm_flexion = {ramp(i, 40, 46, 0.5, 0.3), ramp(i, 40, 46, 0.5, 0.3)};
    q.elbow_flexion = {1.0, 1.0};
    return q;
  };
  const auto hanging = [&](int) {
    PuppetParams q = p;
    q.arm_abduction = {0.2, 0.2};
    q.arm_flexion = {0.3, 0.3};
    q.elbow_flexion = {1.0, 1.0};
    return q;
  };
  Tracker hung(puppet_shoulders());
  const auto rh = run(hung, g, 40, hanging);
  ASSERT_EQ(rh.back().state, TrackState::kTracking) << rh.back().reason;
  const Anthropometry& want = rh.back().body;
  ASSERT_TRUE(rh.back().body_final);

  Tracker waits(puppet_shoulders());
  const auto rw = run(waits, g, 70, script);
  ASSERT_EQ(rw.back().state, TrackState::kTracking) << rw.back().reason;
  // Refine frames over (frame 30 of the track), arms still out: wide, open.
  const PoseResult& mid = rw[38];
  ASSERT_EQ(mid.state, TrackState::kTracking) << mid.reason;
  EXPECT_EQ(mid.body_frames, TrackerOptions{}.refine_frames);
  EXPECT_FALSE(mid.body_final);
  EXPECT_GT(mid.body.shoulder_half_width, want.shoulder_half_width + 0.02 * want.stature);
  // Arms down: the hung arms' width (to a voxel: the first hung frames
  // come as the arms settle), final.
  EXPECT_TRUE(rw.back().body_final);
  EXPECT_NEAR(rw.back().body.shoulder_half_width, want.shoulder_half_width,
              g.voxel_size().x() + 1e-6);
  EXPECT_LT(rw.back().body.shoulder_half_width + 0.01 * want.stature, mid.body.shoulder_half_width);

  TrackerOptions off = puppet_shoulders();
  off.shoulder_hung_wait_frames = 0;
  Tracker stays(off);
  const auto ro = run(stays, g, 70, script);
  ASSERT_EQ(ro.back().state, TrackState::kTracking) << ro.back().reason;
  EXPECT_TRUE(ro[38].body_final);
  EXPECT_NEAR(ro.back().body.shoulder_half_width, mid.body.shoulder_half_width, 1e-9);
}

TEST(Tracker, InitialisesOnForearmsJoinedByAHeldBarWhenTheHandsAreApart) {
  // Both hands hold a bar in front of the pelvis, 0.54 m apart: the two
  // forearm sets are one hull component (the paper's "two distinct
  // forearms" never holds), but the hands lie well apart across D_l2r, so
  // the plane halfway between them splits the forearms.
  const GridSpec g = GridSpec::default_volume(128);
  PuppetParams p;
  p.arm_abduction = {0.1, 0.1};
  p.arm_flexion = {0.3, 0.3};
  p.elbow_flexion = {0.9, 0.9};
  const BodyPose truth = puppet_pose(p);
  Frame f;
  voxelise_body(truth, g, f.sets);
  const Eigen::Vector3d hl = truth.joints[idx(Joint::kHandL)];
  const Eigen::Vector3d hr = truth.joints[idx(Joint::kHandR)];
  ASSERT_GT((hl - hr).norm(), 0.5);
  const double step = 0.5 * g.voxel_size().x();
  for (double t = 0; t <= 1; t += step / (hl - hr).norm()) {
    for (double dy = -0.015; dy <= 0.015; dy += step) {
      for (double dz = -0.015; dz <= 0.015; dz += step) {
        Eigen::Vector3i v;
        if (!g.locate(hl + t * (hr - hl) + Eigen::Vector3d(0, dy, dz), &v)) continue;
        if (f.sets.hull.get(v.x(), v.y(), v.z())) continue;
        f.sets.hull.set(v.x(), v.y(), v.z());
        f.sets.surface.push_back(g.index(v.x(), v.y(), v.z()));
      }
    }
  }
  TrackerOptions paper;
  paper.init_collide_apart_ratio = 0;
  Tracker waits(paper);
  const PoseResult w = waits.update(f.input(g, 0));
  EXPECT_EQ(w.state, TrackState::kInit);
  EXPECT_NE(std::string(w.reason).find("forearms not distinct"), std::string::npos) << w.reason;
  Tracker tracker;  // init_collide_apart_ratio 0.12
  const PoseResult r = tracker.update(f.input(g, 0));
  ASSERT_EQ(r.state, TrackState::kTracking) << r.reason;
  EXPECT_EQ(r.hands, HandsCase::kTwoColliding);
  EXPECT_TRUE(sides_kept(r, truth)) << describe(r, truth);
  for (Joint k : {Joint::kHandL, Joint::kHandR, Joint::kElbowL, Joint::kElbowR}) {
    EXPECT_LT(joint_error(r, truth, idx(k)), 0.06)
        << kJointNames[static_cast<std::size_t>(idx(k))] << " " << describe(r, truth);
  }
  // Hands nearer than the ratio across the body (0.4 L, 0.7 m): still the
  // paper's wait.
  TrackerOptions wide;
  wide.init_collide_apart_ratio = 0.4;
  Tracker strict(wide);
  EXPECT_EQ(strict.update(f.input(g, 0)).state, TrackState::kInit);
}

}  // namespace
}  // namespace hullcap

namespace hullcap {
namespace {

// The widths of an elliptic section (semi-axes a along theta, b across)
// along directions psi.
std::vector<double> ellipse_widths(double a, double b, double theta,
                                   const std::vector<double>& psi) {
  std::vector<double> w;
  for (const double p : psi) {
    const double c = std::cos(p - theta), s = std::sin(p - theta);
    w.push_back(2 * std::sqrt(a * a * c * c + b * b * s * s));
  }
  return w;
}

// Angle between two axes (mod pi), degrees.
double axis_gap_deg(double u, double v) {
  double d = std::fmod(std::abs(u - v), kPi);
  return std::min(d, kPi - d) * 180 / kPi;
}

TEST(SectionAxes, TwoViewDirectionsGiveTheTurnAndItsMirror) {
  // Four cameras 90 degrees apart see two directions; a chest turned 30 or
  // 40 degrees off them has the same widths as one turned as far the other
  // way: both come back, each within a degree.
  const std::vector<double> psi{0, kPi / 2};
  for (const double deg : {20.0, 30.0, 40.0, 45.0}) {
    const double th = deg * kPi / 180;
    std::vector<double> axes;
    section_axes(psi, ellipse_widths(0.17, 0.119, th, psi), 0.7, 0.3, axes);
    ASSERT_FALSE(axes.empty()) << deg;
    double near = 180, mirror = 180;
    for (const double t : axes) {
      near = std::min(near, axis_gap_deg(t, th));
      mirror = std::min(mirror, axis_gap_deg(t, -th));
    }
    EXPECT_LT(near, 1.0) << deg;
    EXPECT_LT(mirror, 1.0) << deg;
  }
}

TEST(SectionAxes, ThreeViewDirectionsGiveOneTurn) {
  // Six cameras 60 degrees apart: one solution, even with the section's
  // depth ratio off the model's (0.6 against 0.7).
  const std::vector<double> psi{0, kPi / 3, 2 * kPi / 3};
  for (const double deg : {10.0, 35.0, 70.0, 125.0}) {
    const double th = deg * kPi / 180;
    std::vector<double> axes;
    section_axes(psi, ellipse_widths(0.17, 0.102, th, psi), 0.7, 0.3, axes);
    ASSERT_EQ(axes.size(), 1U) << deg;
    EXPECT_LT(axis_gap_deg(axes[0], th), 1.0) << deg;
  }
}

TEST(SectionAxes, NothingFromARoundSectionOrOneDirection) {
  // Equal widths from three directions 60 degrees apart: a round section.
  std::vector<double> axes{1.0};
  section_axes(std::vector<double>{0, kPi / 3, 2 * kPi / 3}, std::vector<double>{0.3, 0.3, 0.3},
               0.7, 0.3, axes);
  EXPECT_TRUE(axes.empty());
  section_axes(std::vector<double>{0}, std::vector<double>{0.3}, 0.7, 0.3, axes);
  EXPECT_TRUE(axes.empty());
}

constexpr double kDeg = kPi / 180;

TEST(PickSectionAxis, TakesTheCandidateNearestTheReferenceAsALine) {
  const std::vector<double> axes{49 * kDeg, 131 * kDeg};
  double th = -1;
  ASSERT_TRUE(pick_section_axis(axes, 80 * kDeg, std::nullopt, 0, 0.17, &th));
  EXPECT_NEAR(th, 49 * kDeg, 1e-12);
  // An axis is a line: the reference turned half-way round picks the same.
  th = -1;
  ASSERT_TRUE(pick_section_axis(axes, 260 * kDeg, std::nullopt, 0, 0.17, &th));
  EXPECT_NEAR(th, 49 * kDeg, 1e-12);
  // Beyond max_turn of the reference (31 degrees against 20): none.
  EXPECT_FALSE(pick_section_axis(axes, 80 * kDeg, std::nullopt, 20 * kDeg, 0.17, &th));
  // The mirror within mirror_margin of as near (36 against 46 degrees; 12 asked): none.
  EXPECT_FALSE(pick_section_axis(axes, 85 * kDeg, std::nullopt, 0, 12 * kDeg, &th));
  EXPECT_FALSE(pick_section_axis(std::vector<double>{}, 0, std::nullopt, 0, 0.17, &th));
}

TEST(PickSectionAxis, RefusesACandidateTheTorsosSpreadDoesNotBack) {
  // mb/06_14 at 64^3: the reference (the face) at 80 degrees lies nearer the
  // mirror at 49 than the true axis at 131, which the torso voxels' weak
  // spread (135 degrees) backs.
  const std::vector<double> axes{49 * kDeg, 131 * kDeg};
  double th = -1;
  EXPECT_FALSE(pick_section_axis(axes, 80 * kDeg, 135 * kDeg, 0, 0.17, &th));
  // A spread that backs the nearest candidate lets it through.
  ASSERT_TRUE(pick_section_axis(axes, 80 * kDeg, 40 * kDeg, 0, 0.17, &th));
  EXPECT_NEAR(th, 49 * kDeg, 1e-12);
  // One candidate alone has no mirror to be.
  ASSERT_TRUE(
      pick_section_axis(std::vector<double>{49 * kDeg}, 60 * kDeg, 135 * kDeg, 0, 0.17, &th));
  EXPECT_NEAR(th, 49 * kDeg, 1e-12);
}

}  // namespace
}  // namespace hullcap

namespace hullcap {
namespace {

// Adds to hull an elliptic chest 0.26 m deep and 0.38 m wide about the
// trunk's middle of pose, facing yaw (the puppet's own torso is round).
void add_elliptic_chest(const GridSpec& g, const BodyPose& pose, double yaw, Occupancy& hull) {
  const Eigen::Vector3d c = 0.5 * (pose.joints[static_cast<std::size_t>(idx(Joint::kNeck))] +
                                   pose.joints[static_cast<std::size_t>(idx(Joint::kPelvis))]);
  const Eigen::Vector2d fwd(std::cos(yaw), std::sin(yaw));
  for (int z = 0; z < g.nz; ++z) {
    for (int y = 0; y < g.ny; ++y) {
      for (int x = 0; x < g.nx; ++x) {
        const Eigen::Vector3d q = g.centre(x, y, z) - c;
        const double f = q.head<2>().dot(fwd);
        const double l = q.x() * -fwd.y() + q.y() * fwd.x();
        if (f * f / (0.13 * 0.13) + l * l / (0.19 * 0.19) + q.z() * q.z() / (0.25 * 0.25) <= 1) {
          hull.set(x, y, z);
        }
      }
    }
  }
}

// The surface voxels of s.hull again (occupied, fewer than 26 occupied neighbours).
void surface_of_hull(const GridSpec& g, SyntheticSets& s) {
  s.surface.clear();
  for (std::uint32_t i : s.hull.indices()) {
    const Eigen::Vector3i v = g.coords(i);
    int n = 0;
    for (int dz = -1; dz <= 1; ++dz) {
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const int x = v.x() + dx, y = v.y() + dy, z = v.z() + dz;
          n += g.inside(x, y, z) && s.hull.get(x, y, z) ? 1 : 0;
        }
      }
    }
    if (n < 27) s.surface.push_back(i);
  }
}

// The puppet with an elliptic chest (the studio's bodies have one; the
// puppet's own torso is round), carved as four orthographic cameras on the
// world's +-x and +-y axes carve it: a voxel stays if the body fills some
// voxel of its row along x and some voxel of its row along y, so every
// horizontal section of a body turned off those axes becomes a rectangle
// aligned with them. The skin voxels stay the puppet's own.
void elliptic_chest_two_view_hull(const GridSpec& g, const BodyPose& pose, double yaw,
                                  SyntheticSets& s) {
  add_elliptic_chest(g, pose, yaw, s.hull);
  std::vector<std::uint8_t> along_x(static_cast<std::size_t>(g.ny) * g.nz, 0);
  std::vector<std::uint8_t> along_y(static_cast<std::size_t>(g.nx) * g.nz, 0);
  for (std::uint32_t i : s.hull.indices()) {
    const Eigen::Vector3i v = g.coords(i);
    along_x[static_cast<std::size_t>(v.y() + g.ny * v.z())] = 1;
    along_y[static_cast<std::size_t>(v.x() + g.nx * v.z())] = 1;
  }
  s.hull.clear();
  for (int z = 0; z < g.nz; ++z) {
    for (int y = 0; y < g.ny; ++y) {
      if (along_x[static_cast<std::size_t>(y + g.ny * z)] == 0) continue;
      for (int x = 0; x < g.nx; ++x) {
        if (along_y[static_cast<std::size_t>(x + g.nx * z)] != 0) s.hull.set(x, y, z);
      }
    }
  }
  surface_of_hull(g, s);
}

// Per frame, the heading error (degrees) of D_l2r on the floor and whether
// the chest's widths gave it, for that body turning from facing +x to
// yaw_end before the four views.
struct HeadingRun {
  std::vector<double> error_deg;
  int from_widths = 0;
};

HeadingRun turn_before_two_views(bool widths, double yaw_end) {
  const GridSpec g = GridSpec::default_volume(128);
  TrackerOptions o;
  o.torso_width_heading = widths;
  Tracker tracker(o);
  const std::array<Eigen::Vector3d, 4> cams{Eigen::Vector3d(3, 0, 1.2), Eigen::Vector3d(0, 3, 1.2),
                                            Eigen::Vector3d(-3, 0, 1.2),
                                            Eigen::Vector3d(0, -3, 1.2)};
  HeadingRun out;
  Frame f;
  for (int i = 0; i < 40; ++i) {
    PuppetParams p;
    p.yaw = ramp(i, 5, 30, 0.0, yaw_end);
    p.arm_abduction = {0.1, 0.1};
    const BodyPose pose = puppet_pose(p);
    voxelise_body(pose, g, f.sets);
    elliptic_chest_two_view_hull(g, pose, p.yaw, f.sets);
    TrackerInput in = f.input(g, i);
    in.cameras = cams;
    const PoseResult r = tracker.update(in);
    out.from_widths += r.width_heading ? 1 : 0;
    if (r.state != TrackState::kTracking) {
      out.error_deg.push_back(180);
      continue;
    }
    // The subject's right, facing +x at yaw 0, is -y.
    const Eigen::Vector2d truth(std::sin(p.yaw), -std::cos(p.yaw));
    const Eigen::Vector2d est = r.left_to_right.head<2>().normalized();
    out.error_deg.push_back(std::acos(std::clamp(truth.dot(est), -1.0, 1.0)) * 180 / kPi);
  }
  return out;
}

TEST(Tracker, TakesTheHeadingFromTheChestsWidthsWhenTheHullIsSquare) {
  // Turned 40 degrees from the cameras, the chest's hull section is near a
  // square and its spread says little; the widths across the cameras'
  // lines of sight place the turn, the arms hanging at the sides widening
  // it a little (the fit's model is the chest alone). The puppet's face
  // shell also gives its heading; the studio's does not (see README).
  const HeadingRun widths = turn_before_two_views(true, 40 * kPi / 180);
  const HeadingRun spread = turn_before_two_views(false, 40 * kPi / 180);
  EXPECT_GT(widths.from_widths, 5);
  EXPECT_EQ(spread.from_widths, 0);
  for (std::size_t i = 30; i < widths.error_deg.size(); ++i) {
    EXPECT_LT(widths.error_deg[i], 8)
        << "frame " << i << " (spread alone " << spread.error_deg[i] << ")";
  }
}

// The puppet with an elliptic chest (its own is round), turning from facing
// +x to 60 degrees in four frames while its face stays towards +x (a
// performer turning with the eyes on a screen, or raising the arms: the
// face then lags the chest). The chest's depth axis is not trusted
// (torso_anisotropy 4, as for the weak spread of a chest section with the
// arms raised), so the heading comes from the face and the chest's widths
// before cameras on two view directions. Per frame, the heading error
// (degrees) of D_l2r on the floor.
std::vector<double> turn_with_the_face_behind(int recover_frames) {
  const GridSpec g = GridSpec::default_volume(128);
  TrackerOptions o;
  o.torso_anisotropy = 4;
  // The slab's section with the upper arms' roots: 0.25 m deep, 0.5 m wide.
  o.torso_section_ratio = 0.5;
  o.width_recover_frames = recover_frames;
  Tracker tracker(o);
  const std::array<Eigen::Vector3d, 4> cams{Eigen::Vector3d(3, 0, 1.2), Eigen::Vector3d(0, 3, 1.2),
                                            Eigen::Vector3d(-3, 0, 1.2),
                                            Eigen::Vector3d(0, -3, 1.2)};
  std::vector<double> error_deg;
  Frame f;
  SyntheticSets face;
  VoxeliseOptions no_face;
  no_face.skin_face = false;
  VoxeliseOptions face_only;
  face_only.skin_hand_l = face_only.skin_hand_r = false;
  for (int i = 0; i < 30; ++i) {
    PuppetParams p;
    p.yaw = ramp(i, 12, 16, 0.0, 60 * kPi / 180);
    const double raise = ramp(i, 3, 9, 0.3, 2.6);
    p.arm_abduction = {raise, raise};
    const BodyPose pose = puppet_pose(p);
    voxelise_body(pose, g, f.sets, no_face);
    add_elliptic_chest(g, pose, p.yaw, f.sets.hull);
    surface_of_hull(g, f.sets);
    // The face's skin as the puppet facing +x shows it (the head is a
    // sphere about the vertical: the same voxels, its skin turned).
    PuppetParams ahead = p;
    ahead.yaw = 0;
    voxelise_body(puppet_pose(ahead), g, face, face_only);
    for (std::uint32_t k : face.skin) {
      if (std::binary_search(f.sets.surface.begin(), f.sets.surface.end(), k)) {
        f.sets.skin.push_back(k);
      }
    }
    std::sort(f.sets.skin.begin(), f.sets.skin.end());
    TrackerInput in = f.input(g, i);
    in.cameras = cams;
    const PoseResult r = tracker.update(in);
    if (r.state != TrackState::kTracking) {
      error_deg.push_back(180);
      continue;
    }
    const Eigen::Vector2d truth(std::sin(p.yaw), -std::cos(p.yaw));
    const Eigen::Vector2d est = r.left_to_right.head<2>().normalized();
    error_deg.push_back(std::acos(std::clamp(truth.dot(est), -1.0, 1.0)) * 180 / kPi);
  }
  return error_deg;
}

TEST(Tracker, FollowsTheChestsWidthsThroughATurnTheFaceLags) {
  // The widths' candidates lie 60 degrees from the face's heading, beyond
  // width_max_turn: refused frame after frame. The one the torso's spread
  // picks of the mirror pair holds for width_recover_frames and is taken.
  const std::vector<double> taken = turn_with_the_face_behind(3);
  const std::vector<double> refused = turn_with_the_face_behind(0);
  for (std::size_t i = 20; i < taken.size(); ++i) {
    EXPECT_LT(taken[i], 10) << "frame " << i << " (refused: " << refused[i] << ")";
  }
  EXPECT_GT(refused.back(), 40);
  std::printf("  last frame's heading error: recovered %.1f deg, refused %.1f deg\n", taken.back(),
              refused.back());
}

TEST(PickBySpread, TakesTheCandidateNearestTheSpreadByAMargin) {
  const std::vector<double> axes{49 * kDeg, 131 * kDeg};
  double th = -1;
  ASSERT_TRUE(pick_by_spread(axes, 40 * kDeg, 0.17, &th));
  EXPECT_NEAR(th, 49 * kDeg, 1e-12);
  // Lines: a spread half a turn round picks the same.
  ASSERT_TRUE(pick_by_spread(axes, 220 * kDeg, 0.17, &th));
  EXPECT_NEAR(th, 49 * kDeg, 1e-12);
  ASSERT_TRUE(pick_by_spread(axes, 140 * kDeg, 0.17, &th));
  EXPECT_NEAR(th, 131 * kDeg, 1e-12);
  // Midway (41 against 41 degrees): neither.
  EXPECT_FALSE(pick_by_spread(axes, 90 * kDeg, 0.17, &th));
  // 38 against 44 degrees: 6 apart, under the 10 asked: neither.
  EXPECT_FALSE(pick_by_spread(axes, 93 * kDeg, 10 * kDeg, &th));
  EXPECT_FALSE(pick_by_spread(std::vector<double>{49 * kDeg}, 40 * kDeg, 0.17, &th));
}

}  // namespace
}  // namespace hullcap

namespace hullcap {
namespace {

TEST(Tracker, SplitsTheFeetByTheStanceFootsFootprintWhenTheSwingingFootPassesIt) {
  // Walking forward (+x), two steps of S: the stance foot stays where it
  // was put while the hips pass over it; the swinging foot goes from S / 2
  // behind the hips to S / 2 ahead of them with the knee bent, the feet
  // about a foot's width apart across, so their floor components merge as
  // it passes. The thighs are not split below the crotch (not measured),
  // so the floor components decide. The puppet's feet part cleanly either
  // way (daz/05_14, whose didn't, is the measured case); this checks that
  // the footprint is what splits them and that its split is right.
  const GridSpec g = GridSpec::default_volume(128);
  constexpr double kH = 1.75;
  constexpr double kStep = 0.5;
  constexpr int kSwing = 16;  // frames a step
  constexpr int kStill = 8;
  // The hip flexion that puts the ankle dx ahead of the hip with the knee
  // bent by knee (the puppet's thigh 0.25 h, calf 0.29 h).
  const auto flexion_for = [&](double dx, double knee) {
    double lo = -1.2;
    double hi = 1.2;
    for (int it = 0; it < 40; ++it) {
      const double m = (lo + hi) / 2;
      (0.25 * kH * std::sin(m) + 0.29 * kH * std::sin(m - knee) < dx ? lo : hi) = m;
    }
    return (lo + hi) / 2;
  };
  const auto script = [&](int i) {
    PuppetParams p;
    p.hip_abduction = {-0.07, -0.07};
    const int k = std::max(0, i - kStill);
    const int step = std::min(k / kSwing, 1);
    const double u = std::min(1.0, static_cast<double>(k - step * kSwing) / kSwing);
    const double x0 = -0.45 + kStep * step;  // the hips at the step's start
    const double x = x0 + kStep * u;
    // Step 0 swings the right leg (the left foot planted ahead at x0 + S / 2).
    const std::size_t swing = step % 2 == 0 ? 1 : 0;
    const std::size_t stance = 1 - swing;
    p.position = {x, 0};
    p.hip_flexion[stance] = flexion_for(x0 + kStep / 2 - x, 0);
    p.knee_flexion[swing] = 0.6 * std::sin(kPi * u);
    p.hip_flexion[swing] = flexion_for(kStep * (u - 0.5), p.knee_flexion[swing]);
    return p;
  };
  const auto walk = [&](bool footprint, int* split, int* bad_split) {
    TrackerOptions o = fixed_legs();
    o.measure_crotch = false;
    o.foot_plant_footprint = footprint;
    Tracker tracker(o);
    std::vector<BodyPose> truth;
    const auto rs = run(tracker, g, kStill + 2 * kSwing, script, &truth);
    int bad = 0;
    *split = *bad_split = 0;
    for (std::size_t i = kStill; i < rs.size(); ++i) {
      EXPECT_EQ(rs[i].state, TrackState::kTracking) << describe(rs[i], truth[i]);
      const int n = legs_off(rs[i], truth[i]);
      bad += n;
      if (rs[i].feet_footprint) {
        ++*split;
        *bad_split += n;
      }
    }
    return bad;
  };
  int split = 0;
  int bad_split = 0;
  // Every knee and foot within 10 cm, on the 10 or so frames the feet
  // merge too, and those frames split by the footprint.
  EXPECT_EQ(walk(true, &split, &bad_split), 0);
  EXPECT_GE(split, 8);
  EXPECT_EQ(bad_split, 0);
  // Off: never.
  EXPECT_EQ(walk(false, &split, &bad_split), 0);
  EXPECT_EQ(split, 0);
}

TEST(Tracker, TakesAOneSidedBlobAtAWarmInitialisationForOneHand) {
  // A body measured standing, handed to a fresh tracker whose performer
  // holds the left arm out sideways with the right hand gloved (no skin)
  // for the first 5 frames: one skin blob, out of the right shoulder's reach.
  const GridSpec g = GridSpec::default_volume(128);
  Tracker measuring(fixed_legs());
  const auto rm = run(measuring, g, 25, [](int) { return PuppetParams{}; });
  ASSERT_EQ(rm.back().state, TrackState::kTracking) << rm.back().reason;
  const auto script = [](int) {
    PuppetParams p;
    p.arm_abduction = {1.2, 0.2};
    return p;
  };
  const auto start = [&](bool one_side, std::vector<BodyPose>& truth) {
    TrackerOptions o = fixed_legs();
    o.init_one_hand_side = one_side;
    Tracker known(o);
    known.set_known_body(rm.back().body);
    std::vector<PoseResult> rs;
    Frame f;
    for (int i = 0; i < 10; ++i) {
      const BodyPose pose = puppet_pose(script(i));
      VoxeliseOptions vox;
      vox.skin_hand_r = i >= 5;
      voxelise_body(pose, g, f.sets, vox);
      rs.push_back(known.update(f.input(g, i)));
      truth.push_back(pose);
    }
    return rs;
  };
  std::vector<BodyPose> truth;
  const auto rs = start(true, truth);
  ASSERT_EQ(rs.front().state, TrackState::kTracking) << rs.front().reason;
  EXPECT_TRUE(rs.front().warm_init);
  EXPECT_EQ(rs.front().hands, HandsCase::kOne);
  const auto hand_r = static_cast<std::size_t>(idx(Joint::kHandR));
  EXPECT_LT(joint_error(rs.front(), truth.front(), idx(Joint::kHandL)), 0.05);
  EXPECT_TRUE(rs.front().tracked[hand_r]);
  // The hidden hand hangs from its shoulder, carried (flagged tracked for
  // max_carry_frames) until seen.
  EXPECT_LT(joint_error(rs.front(), truth.front(), idx(Joint::kHandR)), 0.2)
      << describe(rs.front(), truth.front());
  EXPECT_TRUE(rs.back().tracked[hand_r]);
  EXPECT_LT(joint_error(rs.back(), truth.back(), idx(Joint::kHandR)), 0.05);
  // Off: both hands at the blob.
  std::vector<BodyPose> truth_off;
  const auto ro = start(false, truth_off);
  ASSERT_EQ(ro.front().state, TrackState::kTracking) << ro.front().reason;
  EXPECT_EQ(ro.front().hands, HandsCase::kJoined);
  EXPECT_GT(joint_error(ro.front(), truth_off.front(), idx(Joint::kHandR)), 0.4);
}

TEST(Tracker, SwapsTheHandsWhenTheArmsSayTheyHangFromTheOtherShoulders) {
  // Both arms raised forward over the head, the forearms bent in so the
  // hands meet above it: continuity cannot tell them apart there, and they
  // come out crossed. The elbow circles of the swapped assignment hold the
  // arms' voxels (arm_swap_margin) and swap them back.
  const GridSpec g = GridSpec::default_volume(128);
  const auto raise = [&](const TrackerOptions& o, int* swaps) {
    Tracker tracker(o);
    std::vector<BodyPose> truth;
    const auto rs = run(
        tracker, g, 40,
        [](int i) {
          PuppetParams p;
          p.arm_flexion = {ramp(i, 5, 30, 0.0, 2.6), ramp(i, 5, 30, 0.0, 2.6)};
          p.arm_abduction = {0.1, 0.1};
          p.elbow_flexion = {1.0, 1.0};
          return p;
        },
        &truth);
    int off = 0;
    *swaps = 0;
    for (std::size_t i = 0; i < rs.size(); ++i) {
      *swaps += rs[i].arm_swap ? 1 : 0;
      off += joint_error(rs[i], truth[i], idx(Joint::kHandL)) > 0.1 ? 1 : 0;
    }
    return off;
  };
  int swaps = 0;
  EXPECT_EQ(raise(fixed_legs(), &swaps), 0);
  EXPECT_GE(swaps, 1);
  TrackerOptions o = fixed_legs();
  // Off: the left hand is off for the rest of the raise.
  o.arm_swap_margin = 0;
  EXPECT_GE(raise(o, &swaps), 15);
  EXPECT_EQ(swaps, 0);
}

TEST(Tracker, HoldsTheHeadingWhileTheFaceIsHalfHidden) {
  // The body turns 0.6 rad (1.2 degrees a frame); on frames 25 and 26 the
  // left half of the face shows no skin (a hand before it, the studio's
  // small faces on biovision/10_01): the half shell's normal and centroid
  // both lean towards the right half, 0.7 rad off. A face under
  // face_normal_min_share of the last frames' holds the heading instead, for
  // the few frames face_normal_share_decay gives. (The torso's depth axis
  // is off, as in TakesTheHeadingFromTheFacesCentroidWhenTheFaceLooksDown.)
  const GridSpec g = GridSpec::default_volume(128);
  constexpr double kH = 1.75;
  const auto yaw_at = [](int i) { return ramp(i, 10, 40, 0.0, 0.6); };
  const auto turn = [&](const TrackerOptions& o) {
    Tracker tracker(o);
    Frame f;
    double worst = 0;
    for (int i = 0; i < 45; ++i) {
      PuppetParams p;
      p.yaw = yaw_at(i);
      const BodyPose pose = puppet_pose(p);
      voxelise_body(pose, g, f.sets);
      if (i == 25 || i == 26) {
        const Eigen::Vector3d head = pose.joints[static_cast<std::size_t>(idx(Joint::kNeck))] +
                                     Eigen::Vector3d(0, 0, 0.032 * kH);
        const Eigen::Vector3d left(-std::sin(p.yaw), std::cos(p.yaw), 0);
        std::erase_if(f.sets.skin, [&](std::uint32_t id) {
          const Eigen::Vector3i v = g.coords(id);
          const Eigen::Vector3d q = g.centre(v.x(), v.y(), v.z()) - head;
          return q.norm() < 0.15 && q.dot(left) > 0;
        });
      }
      const PoseResult r = tracker.update(f.input(g, i));
      EXPECT_EQ(r.state, TrackState::kTracking) << "frame " << i << ": " << r.reason;
      if (i < 25 || i > 30) continue;
      const Eigen::Vector2d truth(std::cos(p.yaw), std::sin(p.yaw));
      const Eigen::Vector2d est = r.back_to_front.head<2>().normalized();
      worst = std::max(worst, std::acos(std::clamp(truth.dot(est), -1.0, 1.0)));
    }
    return worst;
  };
  TrackerOptions o;
  o.torso_depth_axis = false;
  const double held = turn(o);
  o.face_normal_min_share = 0;
  const double swung = turn(o);
  EXPECT_LT(held, 0.1);
  EXPECT_GT(swung, 0.5);
}

}  // namespace
}  // namespace hullcap
