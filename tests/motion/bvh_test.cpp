// BVH parser and forward kinematics: the format's variants, hand-computed
// positions of CMU T-pose frames, and clear errors on malformed files.
#include "runtime/motion/bvh.hpp"
#include "runtime/core/error.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

namespace hullcap {
namespace {

using ::testing::HasSubstr;

const std::filesystem::path kTestData = std::filesystem::path(HULLCAP_TEST_DATA_DIR) / "bvh";
const std::filesystem::path kCmu = std::filesystem::path(HULLCAP_SHARED_DATA_DIR) / "cmu_mocap_bvh";

std::string read_text(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void expect_near(const Eigen::Vector3d& got, const Eigen::Vector3d& want, double tol = 1e-5) {
  EXPECT_NEAR(got.x(), want.x(), tol) << "got " << got.transpose() << " want " << want.transpose();
  EXPECT_NEAR(got.y(), want.y(), tol) << "got " << got.transpose() << " want " << want.transpose();
  EXPECT_NEAR(got.z(), want.z(), tol) << "got " << got.transpose() << " want " << want.transpose();
}

Eigen::Vector3d at(const BvhClip& clip, const BvhGlobalPose& g, const std::string& name) {
  const int j = clip.find(name);
  EXPECT_GE(j, 0) << name;
  return g.position[static_cast<std::size_t>(j)];
}

Eigen::Vector3d end_site_of(const BvhClip& clip, const BvhGlobalPose& g, const std::string& name) {
  const int j = clip.find(name);
  for (int c : clip.children(j))
    if (clip.joints[static_cast<std::size_t>(c)].end_site)
      return g.position[static_cast<std::size_t>(c)];
  ADD_FAILURE() << name << " has no End Site";
  return Eigen::Vector3d::Zero();
}

// Frame 0 of data/motion/06_14.bvh (always shipped) is the converter's T-pose:
// root at (-0.5564, 18.1838, -1.6585), LeftUpLeg Z -21, Neck X -16, Neck1 X 21,
// Head X 11, LeftArm Z -8, every other rotation 0. Expected values worked out
// by hand from the OFFSETs: a joint = parent + R(parent, global) * OFFSET.
TEST(BvhForwardKinematics, MatchesHandComputedTPoseOfShippedClip) {
  const BvhClip clip = parse_bvh(std::filesystem::path(HULLCAP_DATA_DIR) / "motion" / "06_14.bvh");
  ASSERT_EQ(clip.joints.size(), 38u);  // 31 joints + 7 End Sites
  EXPECT_EQ(clip.channels, 96);
  EXPECT_EQ(clip.frames, 480);
  const BvhGlobalPose g = bvh_forward_kinematics(clip, 0);
  // Spine1 = root + Spine (-0.00908 2.00015 -0.35323) + Spine1 (0.05647 2.02258 0.04270).
  expect_near(at(clip, g, "Spine1"), {-0.509010, 22.206530, -1.969030});
  // Neck1 = Spine1 + Rx(-16) (-0.02074 1.73711 0.13117): y' = y cos - z sin, z' = y sin + z cos.
  expect_near(at(clip, g, "Neck1"), {-0.529750, 23.912503, -2.321754});
  // Head = Neck1 + Rx(-16 + 21 = 5) (-0.02359 1.73615 -0.24320).
  expect_near(at(clip, g, "Head"), {-0.553340, 25.663242, -2.412713});
  // Head's End Site = Head + Rx(5 + 11 = 16) (-0.00579 1.75982 -0.09688).
  expect_near(end_site_of(clip, g, "Head"), {-0.559130, 27.381594, -2.020768});
  // LeftLeg = LeftUpLeg + Rz(-21) (2.43106 -6.67930 0): x' = x cos - y sin, y' = x sin + y cos.
  expect_near(at(clip, g, "LeftUpLeg"), {1.176000, 16.283810, -1.078560});
  expect_near(at(clip, g, "LeftLeg"), {1.051943, 9.176932, -1.078560});
  expect_near(at(clip, g, "LeftFoot"), {0.909644, 1.025010, -1.078560});
  // LeftArm = Spine1 + (3.20537 1.11432 -0.27680); LeftForeArm = + Rz(-8) (5.05923 0 0).
  expect_near(at(clip, g, "LeftArm"), {2.696360, 23.320850, -2.245830});
  expect_near(at(clip, g, "LeftForeArm"), {7.706354, 22.616741, -2.245830});
  expect_near(at(clip, g, "LeftHand"), {11.192058, 22.126858, -2.245830});
}

// The same check on mb/01_01.bvh (the reference), read from the shared
// data folder when it is there. Frame 0: root (9.3722, 17.8693, -17.3198),
// LeftUpLeg Z -17, RightUpLeg Z 17, LeftArm Z -5, RightArm Z 5.
TEST(BvhForwardKinematics, MatchesHandComputedTPoseOf01_01) {
  const auto path = kCmu / "mb" / "01_01.bvh";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "no shared CMU data at " << path;
  const BvhClip clip = parse_bvh(path);
  EXPECT_EQ(clip.frames, 2752);
  EXPECT_NEAR(clip.frame_time, 0.0083333, 1e-12);
  const BvhGlobalPose g = bvh_forward_kinematics(clip, 0);
  expect_near(at(clip, g, "Hips"), {9.3722, 17.8693, -17.3198});
  // LeftUpLeg = root + LHipJoint (0) + (1.36306 -1.79463 0.83929).
  expect_near(at(clip, g, "LeftUpLeg"), {10.735260, 16.074670, -16.480510});
  // LeftLeg = LeftUpLeg + Rz(-17) (2.44811 -6.72613 0): the -17 degrees make the leg vertical.
  expect_near(at(clip, g, "LeftLeg"), {11.109869, 8.926682, -16.480510});
  expect_near(at(clip, g, "LeftFoot"), {11.501936, 1.445574, -16.480510});
  // Head = root + Spine + Spine1 + Neck1 + Head OFFSETs (no rotation on the way).
  expect_near(at(clip, g, "Head"), {9.507090, 25.461340, -17.507880});
  expect_near(end_site_of(clip, g, "Head"), {9.544290, 27.231780, -17.570290});
  expect_near(at(clip, g, "LeftArm"), {12.819600, 23.154630, -17.867140});
  // LeftForeArm = LeftArm + Rz(-5) (4.98300 0 0).
  expect_near(at(clip, g, "LeftForeArm"), {17.783638, 22.720333, -17.867140});
  expect_near(at(clip, g, "LeftHand"), {21.253942, 22.416721, -17.867140});
  // RightForeArm = RightArm + Rz(5) (-5.24190 0 0).
  expect_near(at(clip, g, "RightForeArm"), {1.098637, 22.870928, -17.960580});
}

constexpr const char* kTwoJoints =
    "HIERARCHY\n"
    "ROOT Root\n"
    "{\n"
    "  OFFSET 0 0 0\n"
    "  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    "  JOINT Child\n"
    "  {\n"
    "    OFFSET 0 10 0\n"
    "    CHANNELS 3 Xrotation Yrotation Zrotation\n"
    "    End Site\n"
    "    {\n"
    "      OFFSET 0 0 5\n"
    "    }\n"
    "  }\n"
    "}\n"
    "MOTION\n"
    "Frames: 1\n"
    "Frame Time: 0.5\n"
    "1 2 3 0 90 0 90 90 0\n";

// Rotations compose in the order the joint lists them: the root's ZXY and the
// child's XYZ give different results, and we check both by hand.
TEST(BvhParser, ReadsChannelOrderPerJoint) {
  const BvhClip clip = parse_bvh_text(kTwoJoints, "two.bvh");
  ASSERT_EQ(clip.joints.size(), 3u);
  EXPECT_EQ(clip.joints[0].channels[3], Channel::kZrotation);
  EXPECT_EQ(clip.joints[0].channels[4], Channel::kXrotation);
  EXPECT_EQ(clip.joints[1].channels[0], Channel::kXrotation);
  EXPECT_EQ(clip.joints[1].first_channel, 6);
  EXPECT_TRUE(clip.joints[2].end_site);
  EXPECT_EQ(clip.joints[2].name, "Child End Site");
  EXPECT_DOUBLE_EQ(clip.frame_time, 0.5);
  const BvhGlobalPose g = bvh_forward_kinematics(clip, 0);
  // Root at its position channels; Rx(90) takes the child's (0 10 0) to (0 0 10).
  expect_near(g.position[0], {1, 2, 3}, 1e-12);
  expect_near(g.position[1], {1, 2, 13}, 1e-12);
  // End Site: Rroot * Rx(90) * Ry(90) * (0 0 5) = Rx(90) Rx(90) Ry(90) (0 0 5):
  // Ry(90) (0 0 5) = (5 0 0); unchanged by X rotations.
  expect_near(g.position[2], {6, 2, 13}, 1e-12);
  // The same values read in the order Y, X: the End Site lands elsewhere.
  std::string zyx = kTwoJoints;
  zyx.replace(zyx.find("Xrotation Yrotation Zrotation"), 29, "Yrotation Xrotation Zrotation");
  const BvhClip other = parse_bvh_text(zyx, "other.bvh");
  const BvhGlobalPose g2 = bvh_forward_kinematics(other, 0);
  // Rroot * Ry(90) * Rx(90) * (0 0 5) = Rx(90) Ry(90) (0 -5 0) = Rx(90) (0 -5 0) = (0 0 -5).
  expect_near(g2.position[2], {1, 2, 8}, 1e-12);
}

TEST(BvhParser, LineEndingsAndWhitespaceDoNotMatter) {
  const std::string crlf_tabs = read_text(kTestData / "mini_mb.bvh");
  ASSERT_NE(crlf_tabs.find("\r\n"), std::string::npos);
  ASSERT_NE(crlf_tabs.find('\t'), std::string::npos);
  std::string lf_spaces;
  for (char c : crlf_tabs) {
    if (c == '\r') continue;
    if (c == '\t')
      lf_spaces += "   ";
    else
      lf_spaces += c;
  }
  const BvhClip a = parse_bvh(kTestData / "mini_mb.bvh");
  const BvhClip b = parse_bvh_text(lf_spaces, "lf.bvh");
  ASSERT_EQ(a.joints.size(), b.joints.size());
  for (std::size_t i = 0; i < a.joints.size(); ++i) {
    EXPECT_EQ(a.joints[i].name, b.joints[i].name);
    EXPECT_EQ(a.joints[i].parent, b.joints[i].parent);
    EXPECT_EQ(a.joints[i].offset, b.joints[i].offset);
    EXPECT_EQ(a.joints[i].channels, b.joints[i].channels);
  }
  EXPECT_EQ(a.motion, b.motion);
  EXPECT_EQ(a.frames, 3);
  EXPECT_EQ(a.channels, 51);
}

TEST(BvhParser, RootWithThreeChannelsStaysAtItsOffset) {
  const std::string text =
      "HIERARCHY\nROOT Hips\n{\n OFFSET 1 2 3\n CHANNELS 3 Zrotation Xrotation Yrotation\n"
      " End Site\n {\n  OFFSET 0 4 0\n }\n}\nMOTION\nFrames: 2\nFrame Time: 0.0333333\n"
      "0 0 0\n90 0 0\n";
  const BvhClip clip = parse_bvh_text(text, "root3.bvh");
  EXPECT_EQ(clip.channels, 3);
  expect_near(bvh_forward_kinematics(clip, 0).position[1], {1, 6, 3}, 1e-12);
  // Rz(90) takes (0 4 0) to (-4 0 0).
  expect_near(bvh_forward_kinematics(clip, 1).position[1], {-3, 2, 3}, 1e-12);
}

// The Biovision file stores absolute root positions beside a non-zero root
// OFFSET; position channels therefore replace the OFFSET.
TEST(BvhParser, PositionChannelsReplaceTheOffset) {
  const std::string text =
      "HIERARCHY\nROOT Hips\n{\n OFFSET 5 6 7\n CHANNELS 2 Yposition Xposition\n"
      " End Site\n {\n  OFFSET 0 1 0\n }\n}\nMOTION\nFrames: 1\nFrame Time: 1\n10 20\n";
  const BvhClip clip = parse_bvh_text(text, "pos.bvh");
  expect_near(bvh_forward_kinematics(clip, 0).position[0], {20, 10, 7}, 1e-12);
}

TEST(BvhParser, AcceptsNamesWithSpacesSignsAndExponents) {
  const std::string text =
      "HIERARCHY\nROOT my root{\n OFFSET +1 -2.5e+1 .5\n CHANNELS 0\n End Site {\n OFFSET 0 0 0\n"
      " }\n}\nMOTION\nFrames:\t1\nFrame Time:\t0.0333333\n\n";
  const BvhClip clip = parse_bvh_text(text, "odd.bvh");
  EXPECT_EQ(clip.joints[0].name, "my root");
  expect_near(clip.joints[0].offset, {1, -25, 0.5}, 1e-12);
  EXPECT_EQ(clip.frames, 1);
}

struct Malformed {
  const char* file;
  const char* location;  // "<file>:<line>:"
  const char* says;
};

class BvhMalformed : public ::testing::TestWithParam<Malformed> {};

TEST_P(BvhMalformed, ErrorNamesFileAndLine) {
  const Malformed& m = GetParam();
  const auto path = kTestData / m.file;
  try {
    parse_bvh(path);
    FAIL() << m.file << " parsed without error";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_THAT(what, HasSubstr(path.string() + m.location)) << what;
    EXPECT_THAT(what, HasSubstr(m.says)) << what;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Files, BvhMalformed,
    ::testing::Values(
        Malformed{"truncated_motion.bvh", ":21:",
                  "truncated motion: 2 frames, but 'Frames:' "
                  "(line 17) declares 3"},
        Malformed{"truncated_row.bvh", ":20:", "frame 2: 4 values, expected 9"},
        Malformed{"wrong_channel_count.bvh", ":20:", "frame 2: 8 values, expected 9"},
        Malformed{"too_many_rows.bvh", ":20:", "more motion lines than the 1 declared"},
        Malformed{"bad_number.bvh", ":20:", "value 4 is '1x0', expected a number"},
        Malformed{"bad_offset.bvh", ":8:", "OFFSET: expected a number, found 'ten'"},
        Malformed{"unbalanced_braces.bvh", ":15:", "unbalanced braces: MOTION inside joint 'Hips'"},
        Malformed{"unclosed_eof.bvh",
                  ":13:", "expected '}' closing joint 'Chest' opened at line 6"},
        Malformed{"zero_frames.bvh", ":17:", "Frames: 0, expected at least one frame"},
        Malformed{"bad_channel.bvh", ":9:", "channel 3 is 'Wrotation'"}),
    [](const ::testing::TestParamInfo<Malformed>& param_info) {
      std::string n = param_info.param.file;
      return n.substr(0, n.find('.'));
    });

TEST(BvhParser, MoreMalformedTextsNameTheirLine) {
  const std::string good = read_text(kTestData / "tiny.bvh");
  ASSERT_NO_THROW(parse_bvh_text(good, "tiny.bvh"));
  struct Case {
    std::string from, to, location;
  };
  const std::vector<Case> cases = {
      {"}\nMOTION", "}\n}\nMOTION", "x.bvh:16: expected ROOT or MOTION"},
      {"CHANNELS 3 Zrotation Xrotation Yrotation", "CHANNELS 3 Zrotation Xrotation",
       "x.bvh:10: CHANNELS of 'Chest': declared 3 channels but channel 3 is 'End'"},
      {"CHANNELS 3 Zrotation", "CHANNELS 7 Zrotation",
       "x.bvh:9: CHANNELS: expected a channel count"},
      {"Frame Time: 0.0333333", "Frame Time: -1", "x.bvh:18: Frame Time: expected a positive"},
      {"Frame Time: 0.0333333", "Frame Time: nan", "x.bvh:18: Frame Time: expected a positive"},
      {"Frames: 2", "Frames: two", "x.bvh:17: Frames: expected a frame count"},
      {"HIERARCHY", "HIERARCH", "x.bvh:1: expected HIERARCHY"},
      {"OFFSET 0 5 0\n    }", "OFFSET 0 5 0\n    CHANNELS 1 Xrotation\n    }",
       "x.bvh:13: an End Site has no CHANNELS"},
      {"1 90 0 10 0 0 5 0 0", "1 90 0 10 0 0 5 0 inf", "x.bvh:20: frame 2: value 9 is 'inf'"},
  };
  for (const Case& c : cases) {
    std::string text = good;
    const auto pos = text.find(c.from);
    ASSERT_NE(pos, std::string::npos) << c.from;
    text.replace(pos, c.from.size(), c.to);
    try {
      parse_bvh_text(text, "x.bvh");
      ADD_FAILURE() << "no error for: " << c.to;
    } catch (const Error& e) {
      EXPECT_THAT(e.what(), HasSubstr(c.location));
    }
  }
}

TEST(BvhParser, MissingFileIsAnErrorNamingIt) {
  try {
    parse_bvh(kTestData / "no_such_file.bvh");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("no_such_file.bvh: cannot open"));
  }
}

// Whatever the damage, the parser answers with a value or a hullcap::Error:
// never another exception, never a crash (run under ASan+UBSan in CI).
TEST(BvhParser, RandomDamageGivesErrorsNotCrashes) {
  const std::string good = read_text(kTestData / "mini_mb.bvh");
  std::mt19937 rng(12345);
  const std::string alphabet = "{}\n\r\t -+.e0123456789JOINTEndSiteCHANNELSOFFSETXYZrotation:";
  int parsed = 0;
  int rejected = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    std::string text = good;
    const int edits = 1 + static_cast<int>(rng() % 4);
    for (int e = 0; e < edits && !text.empty(); ++e) {
      const std::size_t pos = rng() % text.size();
      switch (rng() % 4) {
        case 0:
          text.erase(pos, 1 + rng() % 8);
          break;
        case 1:
          text.insert(pos, 1, alphabet[rng() % alphabet.size()]);
          break;
        case 2:
          text[pos] = alphabet[rng() % alphabet.size()];
          break;
        default:
          text.resize(pos);  // truncation
          break;
      }
    }
    try {
      const BvhClip clip = parse_bvh_text(text, "fuzz.bvh");
      ASSERT_EQ(clip.motion.size(),
                static_cast<std::size_t>(clip.frames) * static_cast<std::size_t>(clip.channels));
      ++parsed;
    } catch (const Error& e) {
      EXPECT_THAT(e.what(), HasSubstr("fuzz.bvh:"));
      ++rejected;
    }
  }
  EXPECT_GT(rejected, 1000);
  EXPECT_GT(parsed, 10);
}

TEST(BvhParser, ReadsEveryFileOfEverySharedDialect) {
  if (!std::filesystem::exists(kCmu)) GTEST_SKIP() << "no shared CMU data at " << kCmu;
  int files = 0;
  for (const auto& dir : std::filesystem::directory_iterator(kCmu)) {
    if (!dir.is_directory()) continue;
    for (const auto& f : std::filesystem::directory_iterator(dir.path())) {
      if (f.path().extension() != ".bvh") continue;
      const BvhClip clip = parse_bvh(f.path());
      EXPECT_GT(clip.frames, 100) << f.path();
      EXPECT_EQ(clip.motion.size(), static_cast<std::size_t>(clip.frames * clip.channels));
      ++files;
    }
  }
  EXPECT_EQ(files, 24);
}

}  // namespace
}  // namespace hullcap
