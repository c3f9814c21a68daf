// Skeleton mapping, units / axes / centring, resampling and the warm-up pose:
// every dialect maps to a plausible 15-joint body in world metres, and the
// recorded transform reproduces the truth from the BVH file.
#include "runtime/motion/motion.hpp"
#include "runtime/core/error.hpp"
#include "runtime/motion/skeleton.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace hullcap {
namespace {

using ::testing::HasSubstr;

const std::filesystem::path kTestData = std::filesystem::path(HULLCAP_TEST_DATA_DIR) / "bvh";
const std::filesystem::path kShipped = std::filesystem::path(HULLCAP_DATA_DIR) / "motion";
const std::filesystem::path kCmu = std::filesystem::path(HULLCAP_SHARED_DATA_DIR) / "cmu_mocap_bvh";

const Eigen::Vector3d& J(const BodyPose& b, Joint j) {
  return b.joints[static_cast<std::size_t>(idx(j))];
}

// Bones that are one rigid segment in every dialect (no joint in between that
// could bend): their length must not change from frame to frame.
constexpr std::array<std::array<Joint, 2>, 7> kRigidBones = {{
    {Joint::kNeck, Joint::kHeadTop},
    {Joint::kShoulderL, Joint::kElbowL},
    {Joint::kShoulderR, Joint::kElbowR},
    {Joint::kHipL, Joint::kKneeL},
    {Joint::kHipR, Joint::kKneeR},
    {Joint::kKneeL, Joint::kFootL},
    {Joint::kKneeR, Joint::kFootR},
}};

// The body's own left direction in the horizontal plane, from the hips.
Eigen::Vector3d hips_left(const BodyPose& b) {
  Eigen::Vector3d l = J(b, Joint::kHipL) - J(b, Joint::kHipR);
  l.z() = 0;
  return l.normalized();
}

// Plausibility checks shared by every clip.
void expect_plausible(const MotionClip& m, const std::string& what) {
  SCOPED_TRACE(what);
  ASSERT_GT(m.frames.size(), static_cast<std::size_t>(m.warmup_frames));
  const BodyPose& first = m.frames[static_cast<std::size_t>(m.warmup_frames)];
  // Rigid bones keep their length, warm-up included.
  for (const auto& bone : kRigidBones) {
    const double l0 = (J(first, bone[0]) - J(first, bone[1])).norm();
    EXPECT_GT(l0, 0.05);
    double worst = 0;
    for (const BodyPose& b : m.frames)
      worst = std::max(worst, std::abs((J(b, bone[0]) - J(b, bone[1])).norm() - l0));
    EXPECT_LT(worst, 1e-9) << joint_name(bone[0]) << " - " << joint_name(bone[1]);
  }
  // Standing up at the start: head above neck above pelvis above knees above feet.
  EXPECT_GT(J(first, Joint::kHeadTop).z(), J(first, Joint::kNeck).z());
  EXPECT_GT(J(first, Joint::kNeck).z(), J(first, Joint::kPelvis).z() + 0.3);
  EXPECT_GT(J(first, Joint::kPelvis).z(), J(first, Joint::kKneeL).z());
  EXPECT_GT(J(first, Joint::kKneeL).z(), J(first, Joint::kFootL).z());
  // Left is the subject's left: the hips' left, the feet's forward (ankle ->
  // toe) and up make a right-handed frame in nearly every frame, and the face
  // looks forward.
  // (Biovision feet end straight below the ankle: no toe direction to check.)
  const bool has_toes = (first.toe_l - J(first, Joint::kFootL)).head<2>().norm() > 0.05;
  int toes_forward = 0;
  int face_forward = 0;
  for (const BodyPose& b : m.frames) {
    const Eigen::Vector3d fwd = hips_left(b).cross(Eigen::Vector3d::UnitZ());
    const Eigen::Vector3d feet = (b.toe_l - J(b, Joint::kFootL)) + (b.toe_r - J(b, Joint::kFootR));
    toes_forward += feet.dot(fwd) > 0;
    face_forward += b.head_forward.dot(fwd) > 0;
    EXPECT_NEAR(b.head_forward.norm(), 1.0, 1e-9);
  }
  if (has_toes) {
    EXPECT_GT(toes_forward, 0.9 * static_cast<double>(m.frames.size()));
  }
  EXPECT_GT(face_forward, 0.75 * static_cast<double>(m.frames.size()));
  // Human size: 1.2 to 2.1 m tall, head top 0.1 to 0.3 m above the neck.
  EXPECT_GT(m.height_m, 1.2);
  EXPECT_LT(m.height_m, 2.1);
  const double head = (J(first, Joint::kHeadTop) - J(first, Joint::kNeck)).norm();
  EXPECT_GT(head, 0.08);
  EXPECT_LT(head, 0.3);
  // The hand is midway between the wrist and the fingertips.
  EXPECT_LT((J(first, Joint::kHandL) - 0.5 * (first.wrist_l + first.finger_l)).norm(), 1e-12);
  // Centred on the volume, feet on the floor.
  Eigen::Vector2d mean(0, 0);
  double lowest = 1e9;
  for (std::size_t i = static_cast<std::size_t>(m.warmup_frames); i < m.frames.size(); ++i) {
    const BodyPose& b = m.frames[i];
    mean += J(b, Joint::kPelvis).head<2>();
    for (const Eigen::Vector3d& p : {J(b, Joint::kFootL), J(b, Joint::kFootR), b.toe_l, b.toe_r})
      lowest = std::min(lowest, p.z());
  }
  mean /= static_cast<double>(m.frames.size() - static_cast<std::size_t>(m.warmup_frames));
  EXPECT_LT(mean.norm(), 1e-9);
  EXPECT_NEAR(lowest, 0.0, 1e-9);
}

std::vector<std::filesystem::path> shared_clips() {
  std::vector<std::filesystem::path> out;
  if (!std::filesystem::exists(kCmu)) return out;
  for (const auto& dir : std::filesystem::recursive_directory_iterator(kCmu))
    if (dir.path().extension() == ".bvh") out.push_back(dir.path());
  std::sort(out.begin(), out.end());
  return out;
}

TEST(MotionClip, ShippedDefaultClipsMapAndArePlausible) {
  ASSERT_TRUE(std::filesystem::exists(default_motion_path())) << default_motion_path();
  int n = 0;
  for (const auto& f : std::filesystem::directory_iterator(kShipped)) {
    if (f.path().extension() != ".bvh") continue;
    MotionOptions o;
    o.bvh = f.path();
    const MotionClip m = load_motion(o);
    const bool mb = f.path().filename() == "06_14.bvh";
    EXPECT_EQ(m.dialect, mb ? "cmu_mb" : "daz");
    if (mb) {
      EXPECT_NEAR(m.transform["scale"].get<double>(), 0.056444, 1e-6);
    }
    expect_plausible(m, f.path().string());
    ++n;
  }
  EXPECT_EQ(n, 2);
  // The default clip stays inside the default volume the whole time.
  MotionOptions o;
  const MotionClip m = load_motion(o);
  EXPECT_EQ(m.source, default_motion_path().string());
  for (const BodyPose& b : m.frames) EXPECT_TRUE(b.in_volume);
}

TEST(MotionClip, EverySharedDialectMapsAndIsPlausible) {
  const auto clips = shared_clips();
  if (clips.empty()) GTEST_SKIP() << "no shared CMU data at " << kCmu;
  EXPECT_EQ(clips.size(), 24u);
  const std::map<std::string, std::string> dialect_of_folder = {{"mb", "cmu_mb"},
                                                                {"max", "cmu_max"},
                                                                {"daz", "daz"},
                                                                {"daz_salsa_scaled", "daz"},
                                                                {"biovision_30fps", "biovision"}};
  for (const auto& path : clips) {
    MotionOptions o;
    o.bvh = path;
    const MotionClip m = load_motion(o);
    EXPECT_EQ(m.dialect, dialect_of_folder.at(path.parent_path().filename().string())) << path;
    expect_plausible(m, path.string());
  }
}

// The converter's T-pose (frame 0 of the CMU Motionbuilder clips) with zero
// root rotation faces world +x, with the subject's left on +y and up +z.
TEST(MotionClip, TPoseFacesPlusXWithLeftOnPlusY) {
  MotionOptions o;
  o.bvh = default_motion_path();
  o.skip_rest_frame = false;
  o.warmup_s = 0;
  o.frames = 1;
  const MotionClip m = load_motion(o);
  ASSERT_EQ(m.frames.size(), 1u);
  const BodyPose& t = m.frames[0];
  EXPECT_FALSE(m.transform["rest_frame_dropped"].get<bool>());
  EXPECT_GT(J(t, Joint::kHandL).y(), J(t, Joint::kShoulderL).y() + 0.3);
  EXPECT_LT(J(t, Joint::kHandR).y(), J(t, Joint::kShoulderR).y() - 0.3);
  EXPECT_GT(J(t, Joint::kHipL).y(), J(t, Joint::kHipR).y());
  EXPECT_GT(t.toe_l.x(), J(t, Joint::kFootL).x() + 0.05);
  EXPECT_GT(t.toe_r.x(), J(t, Joint::kFootR).x() + 0.05);
  EXPECT_GT(t.head_forward.x(), 0.8);
  // Arms out level (LeftArm Z -8 degrees in that frame): hands near shoulder height.
  EXPECT_NEAR(J(t, Joint::kHandL).z(), J(t, Joint::kShoulderL).z(), 0.15);
}

TEST(MotionClip, DropsTheSyntheticRestFrame) {
  MotionOptions o;
  o.warmup_s = 0;
  o.fps = 120;
  const MotionClip m = load_motion(o);
  EXPECT_TRUE(m.transform["rest_frame_dropped"].get<bool>());
  EXPECT_EQ(m.frames.size(), 479u);
  EXPECT_DOUBLE_EQ(m.source_frame[0], 1.0);
  // The same clip without its first row has nothing to drop.
  BvhClip clip = parse_bvh(default_motion_path());
  clip.motion.erase(clip.motion.begin(), clip.motion.begin() + clip.channels);
  --clip.frames;
  const MotionClip w = motion_from_bvh(clip, o);
  EXPECT_FALSE(w.transform["rest_frame_dropped"].get<bool>());
  EXPECT_EQ(w.frames.size(), 479u);
  EXPECT_EQ(w.frames[0].joints, m.frames[0].joints);
}

TEST(MotionClip, DropsTheRowsAConverterBlendsOutOfItsRestFrameOver) {
  // The default clip with rows 1-3 replaced by a blend from its rest row 0
  // to row 4 (45 degrees a row on its root, as the Daz conversions do): the
  // motion starts at row 4, as with the blend cut out by hand.
  MotionOptions o;
  o.warmup_s = 0;
  o.fps = 120;
  BvhClip clip = parse_bvh(default_motion_path());
  const auto n = static_cast<std::size_t>(clip.channels);
  for (std::size_t r = 1; r <= 3; ++r) {
    for (std::size_t c = 0; c < n; ++c) {
      clip.motion[r * n + c] =
          clip.motion[c] + (clip.motion[4 * n + c] - clip.motion[c]) * static_cast<double>(r) / 4;
    }
  }
  const MotionClip m = motion_from_bvh(clip, o);
  EXPECT_TRUE(m.transform["rest_frame_dropped"].get<bool>());
  EXPECT_EQ(m.transform["lead_in_rows_dropped"].get<int>(), 4);
  EXPECT_DOUBLE_EQ(m.source_frame[0], 4.0);
  BvhClip cut = parse_bvh(default_motion_path());
  cut.motion.erase(cut.motion.begin(), cut.motion.begin() + 4 * clip.channels);
  cut.frames -= 4;
  const MotionClip w = motion_from_bvh(cut, o);
  EXPECT_EQ(w.transform["lead_in_rows_dropped"].get<int>(), 0);
  ASSERT_EQ(w.frames.size(), m.frames.size());
  for (std::size_t i = 0; i < m.frames.size(); i += 60) {
    for (int k = 0; k < kNumJoints; ++k) {
      EXPECT_LT((m.frames[i].joints[static_cast<std::size_t>(k)] -
                 w.frames[i].joints[static_cast<std::size_t>(k)])
                    .norm(),
                1e-9)
          << "frame " << i;
    }
  }
  // Kept with skip_rest_frame off.
  o.skip_rest_frame = false;
  EXPECT_EQ(motion_from_bvh(clip, o).transform["lead_in_rows_dropped"].get<int>(), 0);
}

// Recompute the truth from the BVH with nothing but the recorded transform:
// p_world = scale * world_from_bvh * p_bvh + translation, at the recorded
// source row, with the recorded joint definitions.
TEST(MotionClip, RecordedTransformReproducesTheTruth) {
  MotionOptions o;
  o.fps = 30;  // 4 motion rows per frame: every clip frame sits on a row
  o.start_s = 0.5;
  o.frames = 60;
  const MotionClip m = load_motion(o);
  ASSERT_EQ(m.frames.size(), 60u);
  const nlohmann::json& tr = m.transform;
  const BvhClip clip = parse_bvh(tr["source"].get<std::string>());
  const double scale = tr["scale"].get<double>();
  Eigen::Matrix3d a;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) a(r, c) = tr["world_from_bvh"][r][c].get<double>();
  EXPECT_NEAR(a.determinant(), 1.0, 1e-12);  // a rotation: handedness kept
  const Eigen::Vector3d t(tr["translation"][0].get<double>(), tr["translation"][1].get<double>(),
                          tr["translation"][2].get<double>());
  const int warm = tr["warmup"]["frames"].get<int>();
  EXPECT_EQ(warm, 30);
  const double first = tr["resample"]["first_source_frame"].get<double>();
  const double per = tr["resample"]["source_frames_per_frame"].get<double>();
  EXPECT_DOUBLE_EQ(first, 1 + 60.0);  // rest row dropped, then 0.5 s at 120 fps
  EXPECT_DOUBLE_EQ(per, 4.0);
  EXPECT_EQ(tr["joints"]["head_top"].get<std::string>(), "End Site of Head");
  EXPECT_EQ(tr["joints"]["head"].get<std::string>(), "Head");
  EXPECT_EQ(tr["joints"]["shoulder_l"].get<std::string>(), "LeftArm");
  EXPECT_EQ(tr["joints"]["elbow_l"].get<std::string>(), "LeftForeArm");
  EXPECT_EQ(tr["joints"]["wrist_l"].get<std::string>(), "LeftHand");
  EXPECT_EQ(tr["joints"]["hip_l"].get<std::string>(), "LeftUpLeg");
  EXPECT_EQ(tr["joints"]["knee_l"].get<std::string>(), "LeftLeg");
  EXPECT_EQ(tr["joints"]["ankle_l"].get<std::string>(), "LeftFoot");
  EXPECT_THAT(tr["joints"]["finger_l"].get<std::string>(),
              HasSubstr("LeftHandIndex1 End Site (the point below LeftHand"));
  for (int i = warm; i < 60; ++i) {
    const double u = first + (i - warm) * per;
    EXPECT_DOUBLE_EQ(m.source_frame[static_cast<std::size_t>(i)], u);
    const BvhGlobalPose g = bvh_forward_kinematics(clip, static_cast<int>(u));
    auto world = [&](const std::string& name) -> Eigen::Vector3d {
      const int j = clip.find(name);
      return scale * (a * g.position[static_cast<std::size_t>(j)]) + t;
    };
    auto end_site = [&](const std::string& name) -> Eigen::Vector3d {
      for (int c : clip.children(clip.find(name)))
        if (clip.joints[static_cast<std::size_t>(c)].end_site)
          return scale * (a * g.position[static_cast<std::size_t>(c)]) + t;
      return Eigen::Vector3d::Zero();
    };
    const BodyPose& b = m.frames[static_cast<std::size_t>(i)];
    const Joints15 truth = truth_from_body(b);
    auto near = [](const Eigen::Vector3d& x, const Eigen::Vector3d& y) {
      return (x - y).norm() < 1e-9;
    };
    EXPECT_TRUE(near(truth[0], end_site("Head")));
    EXPECT_TRUE(near(truth[1], world("Head")));
    EXPECT_TRUE(near(truth[2], world("Hips")));
    EXPECT_TRUE(near(truth[3], world("LeftArm")));
    EXPECT_TRUE(near(truth[6], world("RightForeArm")));
    EXPECT_TRUE(near(truth[7], 0.5 * (world("LeftHand") + end_site("LeftHandIndex1"))));
    EXPECT_TRUE(near(truth[10], world("RightUpLeg")));
    EXPECT_TRUE(near(truth[11], world("LeftLeg")));
    EXPECT_TRUE(near(truth[14], world("RightFoot")));
    EXPECT_TRUE(near(b.toe_l, end_site("LeftToeBase")));
    EXPECT_TRUE(near(b.chest, world("Spine1")));
  }
}

TEST(MotionClip, ResamplesWithSlerpBetweenRows) {
  const BvhClip clip = parse_bvh(default_motion_path());
  MotionOptions o;
  o.warmup_s = 0;
  o.fps = 120;
  const MotionClip full = motion_from_bvh(clip, o);
  o.fps = 48;  // 2.5 rows per frame: every other frame falls halfway between rows
  const MotionClip half = motion_from_bvh(clip, o);
  EXPECT_EQ(half.frames.size(), (full.frames.size() - 1) * 2 / 5 + 1);
  EXPECT_DOUBLE_EQ(half.source_frame[1], 1 + 2.5);
  // Bone lengths survive interpolation (a lerp of positions would shorten
  // them), and the halfway frame lies between its neighbours.
  const BodyPose& mid = half.frames[1];
  const BodyPose& f0 = full.frames[2];
  const BodyPose& f1 = full.frames[3];
  const double upper = (J(f0, Joint::kShoulderL) - J(f0, Joint::kElbowL)).norm();
  EXPECT_NEAR((J(mid, Joint::kShoulderL) - J(mid, Joint::kElbowL)).norm(), upper, 1e-9);
  // The two runs centre on different frame sets: same BVH point, shifted.
  Eigen::Vector3d shift;
  for (int k = 0; k < 3; ++k)
    shift[k] = half.transform["translation"][k].get<double>() -
               full.transform["translation"][k].get<double>();
  const Eigen::Vector3d expected_pelvis =
      0.5 * (J(f0, Joint::kPelvis) + J(f1, Joint::kPelvis)) + shift;
  EXPECT_LT((J(mid, Joint::kPelvis) - expected_pelvis).norm(), 1e-9);  // root translation: lerp
  const Eigen::Vector3d hand_mid = 0.5 * (J(f0, Joint::kHandL) + J(f1, Joint::kHandL)) + shift;
  EXPECT_LT((J(mid, Joint::kHandL) - hand_mid).norm(), 0.01);  // rotations: close to the chord
}

TEST(MotionClip, StartAndFramesSelectTheRange) {
  MotionOptions o;
  o.fps = 30;
  o.warmup_s = 0.5;
  o.start_s = 1.0;
  o.frames = 40;
  const MotionClip m = load_motion(o);
  EXPECT_EQ(m.frames.size(), 40u);
  EXPECT_EQ(m.warmup_frames, 15);
  EXPECT_DOUBLE_EQ(m.source_frame[14], -1);
  EXPECT_DOUBLE_EQ(m.source_frame[15], 1 + 120.0);
  EXPECT_DOUBLE_EQ(m.source_frame[39], 1 + 120.0 + 24 * 4);
  // All to the end: 479 rows after the rest frame span 478 / 4 = 119.5 frame steps.
  o.frames = -1;
  o.start_s = 0;
  EXPECT_EQ(load_motion(o).frames.size(), 15u + 120u);
  o.frames = 1000;
  try {
    load_motion(o);
    FAIL() << "no error for too many frames";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("frames = 1000"));
  }
  o.frames = -1;
  o.start_s = 60;
  try {
    load_motion(o);
    FAIL() << "no error for a start past the end";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("start_s = 60"));
  }
}

// The paper's initialisation assumptions (section 5): standing, hands below
// the head, feet apart; then a smooth blend into the clip.
TEST(MotionClip, WarmupPoseSatisfiesInitialisationAndBlendsSmoothly) {
  const std::vector<std::filesystem::path> clips = {default_motion_path(), kShipped / "03_03.bvh",
                                                    kTestData / "mini_mb.bvh"};
  for (const auto& path : clips) {
    SCOPED_TRACE(path.string());
    MotionOptions o;
    o.bvh = path;
    o.fps = 30;
    o.warmup_s = 1.0;
    o.skip_rest_frame = path.filename() != "mini_mb.bvh";
    o.frames = path.filename() == "mini_mb.bvh" ? 30 + 1 : 45;
    const MotionClip m = load_motion(o);
    ASSERT_EQ(m.warmup_frames, 30);
    const BodyPose& w = m.frames[0];
    const double top = J(w, Joint::kHeadTop).z();
    EXPECT_GT(top, 0.95 * m.height_m);  // standing straight
    EXPECT_LT(J(w, Joint::kHandL).z(), J(w, Joint::kNeck).z() - 0.3);
    EXPECT_LT(J(w, Joint::kHandR).z(), J(w, Joint::kNeck).z() - 0.3);
    // Feet apart (ankles at least 25 cm) and on the floor.
    EXPECT_GT((J(w, Joint::kFootL) - J(w, Joint::kFootR)).norm(), 0.25);
    const double lowest =
        std::min({J(w, Joint::kFootL).z(), J(w, Joint::kFootR).z(), w.toe_l.z(), w.toe_r.z()});
    EXPECT_NEAR(lowest, 0.0, 1e-9);
    // Hands apart from the body (two distinct forearms): out from the hips.
    const Eigen::Vector3d left = hips_left(w);
    EXPECT_GT((J(w, Joint::kHandL) - J(w, Joint::kPelvis)).dot(left), 0.2);
    EXPECT_LT((J(w, Joint::kHandR) - J(w, Joint::kPelvis)).dot(left), -0.2);
    // Faces like the clip's first frame.
    const BodyPose& c0 = m.frames[30];
    EXPECT_GT(hips_left(w).dot(hips_left(c0)), 0.95);
    // Held still first, then no joint jumps more than 6 cm per frame (1.8 m/s)
    // through the blend and into the clip.
    EXPECT_EQ(J(m.frames[1], Joint::kHandL), J(w, Joint::kHandL));
    for (int i = 1; i <= 30; ++i)
      for (int j = 0; j < kNumJoints; ++j) {
        const double step =
            (m.frames[static_cast<std::size_t>(i)].joints[static_cast<std::size_t>(j)] -
             m.frames[static_cast<std::size_t>(i - 1)].joints[static_cast<std::size_t>(j)])
                .norm();
        EXPECT_LT(step, 0.06) << "frame " << i << " " << kJointNames[static_cast<std::size_t>(j)];
      }
  }
}

TEST(MotionClip, HeightRescalesThePerformer) {
  MotionOptions o;
  o.warmup_s = 0;
  o.frames = 10;
  const MotionClip base = load_motion(o);
  o.height_m = 1.80;
  const MotionClip tall = load_motion(o);
  EXPECT_NEAR(tall.height_m, 1.80, 1e-12);
  const double ratio = 1.80 / base.height_m;
  EXPECT_NEAR(tall.transform["scale"].get<double>(), base.transform["scale"].get<double>() * ratio,
              1e-12);
  const BodyPose& a = base.frames[5];
  const BodyPose& b = tall.frames[5];
  EXPECT_NEAR((J(b, Joint::kHipL) - J(b, Joint::kKneeL)).norm(),
              ratio * (J(a, Joint::kHipL) - J(a, Joint::kKneeL)).norm(), 1e-9);
  o.height_m = 0;
  o.scale = 0.05;
  EXPECT_DOUBLE_EQ(load_motion(o).transform["scale"].get<double>(), 0.05);
}

TEST(MotionClip, DetectsUnitsOfUndocumentedDialects) {
  // mini_mb.bvh is 165 units tall: centimetres.
  MotionOptions o;
  o.bvh = kTestData / "mini_mb.bvh";
  o.skip_rest_frame = false;
  const MotionClip m = load_motion(o);
  EXPECT_EQ(m.dialect, "generic");
  EXPECT_DOUBLE_EQ(m.transform["scale"].get<double>(), 0.01);
  EXPECT_NEAR(m.height_m, 1.65, 1e-12);
  EXPECT_THAT(m.transform["scale_source"].get<std::string>(), HasSubstr("centimetre"));
  const auto daz = kCmu / "daz" / "02_02.bvh";
  if (!std::filesystem::exists(daz)) GTEST_SKIP() << "no shared CMU data at " << daz;
  o.bvh = daz;
  o.skip_rest_frame = true;
  const MotionClip d = load_motion(o);
  EXPECT_EQ(d.dialect, "daz");
  EXPECT_DOUBLE_EQ(d.transform["scale"].get<double>(), 0.01);
  // The Daz head has no End Site: the top is placed above the eyes.
  EXPECT_THAT(d.transform["joints"]["head_top"].get<std::string>(), HasSubstr("local +y"));
  EXPECT_EQ(d.transform["joints"]["shoulder_l"].get<std::string>(), "lShldr");
  EXPECT_EQ(d.transform["joints"]["ankle_r"].get<std::string>(), "rFoot");
}

TEST(MotionClip, UnknownSkeletonIsAnErrorNamingTheFile) {
  MotionOptions o;
  o.bvh = kTestData / "tiny.bvh";
  try {
    load_motion(o);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("tiny.bvh: no joint for head (looked for Head, head)"));
  }
}

TEST(MotionOptions, CheckNamesTheBadField) {
  auto error_of = [](MotionOptions o) -> std::string {
    try {
      o.check();
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  MotionOptions o;
  EXPECT_EQ(error_of(o), "");
  o.fps = 0;
  EXPECT_THAT(error_of(o), HasSubstr("fps = 0"));
  o = MotionOptions{};
  o.start_s = -1;
  EXPECT_THAT(error_of(o), HasSubstr("start_s"));
  o = MotionOptions{};
  o.frames = -2;
  EXPECT_THAT(error_of(o), HasSubstr("frames"));
  o = MotionOptions{};
  o.scale = -1;
  EXPECT_THAT(error_of(o), HasSubstr("scale"));
  o = MotionOptions{};
  o.height_m = 12;
  EXPECT_THAT(error_of(o), HasSubstr("height_m"));
  o = MotionOptions{};
  o.warmup_s = std::nan("");
  EXPECT_THAT(error_of(o), HasSubstr("warmup_s"));
  o = MotionOptions{};
  o.volume_max.x() = -5;
  EXPECT_THAT(error_of(o), HasSubstr("volume"));
}

}  // namespace
}  // namespace hullcap
