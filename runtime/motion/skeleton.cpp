#include "runtime/motion/skeleton.hpp"

#include "runtime/core/error.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <initializer_list>
#include <string_view>

namespace hullcap {
namespace {

constexpr std::array<std::string_view, kNumBodyPoints> kPointNames = {
    "head_top", "head",    "pelvis",  "chest",    "shoulder_l", "shoulder_r", "elbow_l",
    "elbow_r",  "wrist_l", "wrist_r", "finger_l", "finger_r",   "hip_l",      "hip_r",
    "knee_l",   "knee_r",  "ankle_l", "ankle_r",  "toe_l",      "toe_r"};

// Names of the same joint in the dialects we know, most specific first: the
// Motionbuilder "LeftShoulder" is the collar bone, so "LeftArm" must win where
// both exist (3dsMax and Biovision call the real shoulder "LeftShoulder").
struct Aliases {
  BodyPointId id;
  std::initializer_list<std::string_view> names;
};

const std::array<Aliases, 14>& joint_aliases() {
  static const std::array<Aliases, 14> kAliases = {{
      {BodyPointId::kHead, {"Head", "head"}},
      {BodyPointId::kPelvis, {"Hips", "hip", "Hip", "hips", "pelvis", "Pelvis"}},
      {BodyPointId::kShoulderL, {"LeftArm", "lShldr", "LeftUpArm", "LeftShoulder"}},
      {BodyPointId::kShoulderR, {"RightArm", "rShldr", "RightUpArm", "RightShoulder"}},
      {BodyPointId::kElbowL, {"LeftForeArm", "lForeArm", "LeftLowArm", "LeftElbow"}},
      {BodyPointId::kElbowR, {"RightForeArm", "rForeArm", "RightLowArm", "RightElbow"}},
      {BodyPointId::kWristL, {"LeftHand", "lHand", "LeftWrist"}},
      {BodyPointId::kWristR, {"RightHand", "rHand", "RightWrist"}},
      {BodyPointId::kHipL, {"LeftUpLeg", "lThigh", "LeftThigh", "LeftHip"}},
      {BodyPointId::kHipR, {"RightUpLeg", "rThigh", "RightThigh", "RightHip"}},
      {BodyPointId::kKneeL, {"LeftLeg", "lShin", "LeftLowLeg", "LeftShin", "LeftKnee"}},
      {BodyPointId::kKneeR, {"RightLeg", "rShin", "RightLowLeg", "RightShin", "RightKnee"}},
      {BodyPointId::kAnkleL, {"LeftFoot", "lFoot", "LeftAnkle"}},
      {BodyPointId::kAnkleR, {"RightFoot", "rFoot", "RightAnkle"}},
  }};
  return kAliases;
}

constexpr std::size_t at(BodyPointId id) { return static_cast<std::size_t>(id); }

bool is_ancestor(const BvhClip& clip, int ancestor, int joint) {
  for (int j = clip.joints[static_cast<std::size_t>(joint)].parent; j >= 0;
       j = clip.joints[static_cast<std::size_t>(j)].parent)
    if (j == ancestor) return true;
  return false;
}

int common_ancestor(const BvhClip& clip, int a, int b) {
  for (int j = clip.joints[static_cast<std::size_t>(a)].parent; j >= 0;
       j = clip.joints[static_cast<std::size_t>(j)].parent)
    if (is_ancestor(clip, j, b)) return j;
  return -1;
}

// The descendant of `joint` farthest from it in the rest pose: the tip of the
// longest finger below a wrist, the toe tip below an ankle.
int farthest_descendant(const BvhClip& clip, const BvhGlobalPose& rest, int joint) {
  int best = -1;
  double best_d = 0;
  for (std::size_t i = 0; i < clip.joints.size(); ++i) {
    if (!is_ancestor(clip, joint, static_cast<int>(i))) continue;
    const double d = (rest.position[i] - rest.position[static_cast<std::size_t>(joint)]).norm();
    if (d > best_d) {
      best_d = d;
      best = static_cast<int>(i);
    }
  }
  return best;
}

std::string detect_dialect(const BvhClip& clip) {
  auto has = [&](std::string_view n) { return clip.find(n) >= 0; };
  if (has("LHipJoint") && has("LeftUpLeg")) return "cmu_mb";
  if (has("LHipJoint") && has("LeftHip")) return "cmu_max";
  if (has("lThigh") && has("lShldr")) return "daz";
  if (has("LeftHip") && has("LeftAnkle") && has("LeftWrist")) return "biovision";
  return "generic";
}

}  // namespace

nlohmann::json SkeletonMap::definitions_json() const {
  nlohmann::json j = nlohmann::json::object();
  for (std::size_t i = 0; i < kPointNames.size(); ++i)
    j[std::string(kPointNames[i])] = definition[i];
  return j;
}

SkeletonMap map_skeleton(const BvhClip& clip) {
  HULLCAP_CHECK(!clip.joints.empty(), "clip '{}' has no joints", clip.file);
  SkeletonMap map;
  map.dialect = detect_dialect(clip);
  if (map.dialect == "cmu_mb" || map.dialect == "cmu_max") {
    // CMU's FAQ: ASF length units are (1.0 / 0.45) inches.
    map.unit_m = (1.0 / 0.45) * 2.54 / 100.0;
  }

  for (const Aliases& a : joint_aliases()) {
    int found = -1;
    for (std::string_view n : a.names) {
      found = clip.find(n);
      if (found >= 0) break;
    }
    if (found < 0) {
      if (a.id == BodyPointId::kPelvis) {
        found = 0;  // any file: the root is the pelvis
      } else {
        throw Error(
            fmt::format("{}: no joint for {} (looked for {}); the skeleton's joints do "
                        "not follow a known BVH naming",
                        clip.file, kPointNames[at(a.id)], fmt::join(a.names, ", ")));
      }
    }
    map.points[at(a.id)].joint = found;
    map.definition[at(a.id)] = clip.joints[static_cast<std::size_t>(found)].name;
  }

  // Each limb chain must really be a chain, or the names lie.
  const std::array<std::array<BodyPointId, 2>, 8> chains = {{
      {BodyPointId::kShoulderL, BodyPointId::kElbowL},
      {BodyPointId::kElbowL, BodyPointId::kWristL},
      {BodyPointId::kShoulderR, BodyPointId::kElbowR},
      {BodyPointId::kElbowR, BodyPointId::kWristR},
      {BodyPointId::kHipL, BodyPointId::kKneeL},
      {BodyPointId::kKneeL, BodyPointId::kAnkleL},
      {BodyPointId::kHipR, BodyPointId::kKneeR},
      {BodyPointId::kKneeR, BodyPointId::kAnkleR},
  }};
  for (const auto& c : chains) {
    const int upper = map.points[at(c[0])].joint;
    const int lower = map.points[at(c[1])].joint;
    if (!is_ancestor(clip, upper, lower))
      throw Error(
          fmt::format("{}: joint '{}' (line {}) is not below '{}' (line {}), expected the "
                      "chain {} -> {}",
                      clip.file, clip.joints[static_cast<std::size_t>(lower)].name,
                      clip.joints[static_cast<std::size_t>(lower)].line,
                      clip.joints[static_cast<std::size_t>(upper)].name,
                      clip.joints[static_cast<std::size_t>(upper)].line, kPointNames[at(c[0])],
                      kPointNames[at(c[1])]));
  }

  BvhLocalPose rest_local;
  bvh_rest_pose(clip, rest_local);
  BvhGlobalPose rest;
  bvh_forward_kinematics(clip, rest_local, rest);

  // Ends of the hand and foot chains.
  const std::array<std::array<BodyPointId, 2>, 4> ends = {{
      {BodyPointId::kWristL, BodyPointId::kFingerL},
      {BodyPointId::kWristR, BodyPointId::kFingerR},
      {BodyPointId::kAnkleL, BodyPointId::kToeL},
      {BodyPointId::kAnkleR, BodyPointId::kToeR},
  }};
  for (const auto& e : ends) {
    const int from = map.points[at(e[0])].joint;
    const int tip = farthest_descendant(clip, rest, from);
    if (tip < 0)
      throw Error(
          fmt::format("{}: nothing below joint '{}' (line {}): expected an End Site or "
                      "joint marking the end of the {} chain",
                      clip.file, clip.joints[static_cast<std::size_t>(from)].name,
                      clip.joints[static_cast<std::size_t>(from)].line,
                      e[1] == BodyPointId::kToeL || e[1] == BodyPointId::kToeR ? "foot" : "hand"));
    map.points[at(e[1])].joint = tip;
    map.definition[at(e[1])] =
        fmt::format("{} (the point below {} farthest from it in the rest pose)",
                    clip.joints[static_cast<std::size_t>(tip)].name,
                    clip.joints[static_cast<std::size_t>(from)].name);
  }

  // The chest: the spine joint the two arms branch from.
  const int chest = common_ancestor(clip, map.points[at(BodyPointId::kShoulderL)].joint,
                                    map.points[at(BodyPointId::kShoulderR)].joint);
  if (chest < 0)
    throw Error(fmt::format("{}: the two shoulders have no common parent joint", clip.file));
  map.points[at(BodyPointId::kChest)].joint = chest;
  map.definition[at(BodyPointId::kChest)] =
      fmt::format("{} (where the arms branch from the spine)",
                  clip.joints[static_cast<std::size_t>(chest)].name);

  // The head top: the head's own End Site (CMU). Daz heads end in eye joints
  // instead: there the top is on the head's up axis, twice the eyes' height
  // above the head joint (the eyes sit about halfway up the skull); with
  // nothing above the head joint, one head-OFFSET length above it.
  const int head = map.points[at(BodyPointId::kHead)].joint;
  const std::string& head_name = clip.joints[static_cast<std::size_t>(head)].name;
  BodyPoint& top = map.points[at(BodyPointId::kHeadTop)];
  // (A zero End Site OFFSET, as in files re-serialised by some tools, marks nothing.)
  for (int c : clip.children(head)) {
    const BvhJoint& child = clip.joints[static_cast<std::size_t>(c)];
    if (child.end_site && child.offset.norm() > 1e-9) {
      top.joint = c;
      map.definition[at(BodyPointId::kHeadTop)] = fmt::format("End Site of {}", head_name);
      break;
    }
  }
  if (top.joint < 0) {
    double max_up = 0;
    for (std::size_t i = 0; i < clip.joints.size(); ++i)
      if (is_ancestor(clip, head, static_cast<int>(i)))
        max_up = std::max(max_up,
                          rest.position[i].y() - rest.position[static_cast<std::size_t>(head)].y());
    std::string why;
    double up = 2.0 * max_up;
    if (up > 0) {
      why =
          fmt::format("twice the height of the highest point below {} in the rest pose", head_name);
    } else {
      up = clip.joints[static_cast<std::size_t>(head)].offset.norm();
      why = fmt::format("the length of {}'s OFFSET", head_name);
      if (!(up > 0))
        throw Error(
            fmt::format("{}: joint '{}' (line {}) has no End Site, children or OFFSET to "
                        "place the top of the head from",
                        clip.file, head_name, clip.joints[static_cast<std::size_t>(head)].line));
    }
    top.joint = head;
    top.local = Eigen::Vector3d(0, up, 0);
    map.definition[at(BodyPointId::kHeadTop)] = fmt::format(
        "{} + {:.6g} units along its local +y ({}: no usable End Site)", head_name, up, why);
  }
  return map;
}

Eigen::Vector3d body_point(const SkeletonMap& map, const BvhGlobalPose& pose, BodyPointId id) {
  const BodyPoint& p = map.at(id);
  const auto j = static_cast<std::size_t>(p.joint);
  if (p.local.isZero()) return pose.position[j];
  return pose.position[j] + pose.rotation[j] * p.local;
}

BodyPose body_from_pose(const SkeletonMap& map, const BvhGlobalPose& pose, double scale,
                        const Eigen::Matrix3d& world_from_bvh, const Eigen::Vector3d& translation) {
  const Eigen::Matrix3d m = scale * world_from_bvh;
  auto world = [&](BodyPointId id) -> Eigen::Vector3d {
    return m * body_point(map, pose, id) + translation;
  };
  BodyPose b;
  auto set = [&](Joint j, BodyPointId id) {
    b.joints[static_cast<std::size_t>(idx(j))] = world(id);
  };
  set(Joint::kHeadTop, BodyPointId::kHeadTop);
  set(Joint::kNeck, BodyPointId::kHead);
  set(Joint::kPelvis, BodyPointId::kPelvis);
  set(Joint::kShoulderL, BodyPointId::kShoulderL);
  set(Joint::kShoulderR, BodyPointId::kShoulderR);
  set(Joint::kElbowL, BodyPointId::kElbowL);
  set(Joint::kElbowR, BodyPointId::kElbowR);
  set(Joint::kHipL, BodyPointId::kHipL);
  set(Joint::kHipR, BodyPointId::kHipR);
  set(Joint::kKneeL, BodyPointId::kKneeL);
  set(Joint::kKneeR, BodyPointId::kKneeR);
  set(Joint::kFootL, BodyPointId::kAnkleL);
  set(Joint::kFootR, BodyPointId::kAnkleR);
  b.wrist_l = world(BodyPointId::kWristL);
  b.wrist_r = world(BodyPointId::kWristR);
  b.finger_l = world(BodyPointId::kFingerL);
  b.finger_r = world(BodyPointId::kFingerR);
  b.joints[static_cast<std::size_t>(idx(Joint::kHandL))] = 0.5 * (b.wrist_l + b.finger_l);
  b.joints[static_cast<std::size_t>(idx(Joint::kHandR))] = 0.5 * (b.wrist_r + b.finger_r);
  b.toe_l = world(BodyPointId::kToeL);
  b.toe_r = world(BodyPointId::kToeR);
  b.chest = world(BodyPointId::kChest);
  // BVH skeletons face +z in their rest pose.
  const auto head = static_cast<std::size_t>(map.at(BodyPointId::kHead).joint);
  const Eigen::Vector3d fwd = world_from_bvh * (pose.rotation[head] * Eigen::Vector3d::UnitZ());
  b.head_forward = fwd.normalized();
  return b;
}

}  // namespace hullcap
