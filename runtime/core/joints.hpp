// The 15 joints of the body model (DESIGN.md order and names) and the pose
// types that flow between the studio, the tracker and the sinks.
#pragma once

#include <Eigen/Core>

#include <array>
#include <optional>
#include <string_view>

namespace hullcap {

enum class Joint : int {
  kHeadTop = 0,
  kNeck,
  kPelvis,
  kShoulderL,
  kShoulderR,
  kElbowL,
  kElbowR,
  kHandL,
  kHandR,
  kHipL,
  kHipR,
  kKneeL,
  kKneeR,
  kFootL,
  kFootR,
};

inline constexpr int kNumJoints = 15;

inline constexpr std::array<std::string_view, kNumJoints> kJointNames = {
    "head_top", "neck",  "pelvis", "shoulder_l", "shoulder_r", "elbow_l", "elbow_r", "hand_l",
    "hand_r",   "hip_l", "hip_r",  "knee_l",     "knee_r",     "foot_l",  "foot_r"};

// Bones of the 15-joint skeleton as (parent, child) pairs.
inline constexpr std::array<std::array<Joint, 2>, 14> kBones = {{
    {Joint::kNeck, Joint::kHeadTop},
    {Joint::kNeck, Joint::kPelvis},
    {Joint::kNeck, Joint::kShoulderL},
    {Joint::kNeck, Joint::kShoulderR},
    {Joint::kShoulderL, Joint::kElbowL},
    {Joint::kShoulderR, Joint::kElbowR},
    {Joint::kElbowL, Joint::kHandL},
    {Joint::kElbowR, Joint::kHandR},
    {Joint::kPelvis, Joint::kHipL},
    {Joint::kPelvis, Joint::kHipR},
    {Joint::kHipL, Joint::kKneeL},
    {Joint::kHipR, Joint::kKneeR},
    {Joint::kKneeL, Joint::kFootL},
    {Joint::kKneeR, Joint::kFootR},
}};

constexpr int idx(Joint j) { return static_cast<int>(j); }
std::string_view joint_name(Joint j);
// Returns the joint of that name, or nullopt.
std::optional<Joint> joint_from_name(std::string_view name);

// 15 joint positions in world metres (z up).
using Joints15 = std::array<Eigen::Vector3d, kNumJoints>;
// Eigen's fixed-size vectors are not zeroed by `{}` (their default constructor
// leaves them uninitialised), so `Joints15 j{}` holds garbage: start from this.
inline Joints15 zero_joints() {
  Joints15 j;
  for (auto& p : j) p.setZero();
  return j;
}

// Everything the studio needs to dress a performer for one instant: the 15
// truth joints plus the few extra points a body surface needs. World metres.
struct BodyPose {
  Joints15 joints = zero_joints();
  Eigen::Vector3d toe_l{0, 0, 0};  // end of the left foot (toe tip)
  Eigen::Vector3d toe_r{0, 0, 0};
  Eigen::Vector3d wrist_l{0, 0, 0};  // LeftHand joint (wrist); hand_l is mid-hand
  Eigen::Vector3d wrist_r{0, 0, 0};
  Eigen::Vector3d finger_l{0, 0, 0};  // end of the left fingers
  Eigen::Vector3d finger_r{0, 0, 0};
  Eigen::Vector3d chest{0, 0, 0};         // upper spine (between shoulders), for the torso shape
  Eigen::Vector3d head_forward{1, 0, 0};  // unit vector: direction the face points
  bool in_volume = true;
};

}  // namespace hullcap
