// Maps a BVH hierarchy (CMU Motionbuilder / 3dsMax / Daz / Biovision dialects,
// or any file using their names) onto our 15 joints and the BodyPose extras,
// following DESIGN.md's truth definitions.
#pragma once

#include "runtime/core/joints.hpp"
#include "runtime/motion/bvh.hpp"

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <array>
#include <string>

namespace hullcap {

// A point fixed to a joint: position = global(joint) * local. End Sites are
// joints too, so most points have local = 0.
struct BodyPoint {
  int joint = -1;
  Eigen::Vector3d local{0, 0, 0};  // file units, in the joint's frame
};

enum class BodyPointId : int {
  kHeadTop = 0,
  kHead,  // the head joint = our neck (the paper's B)
  kPelvis,
  kChest,
  kShoulderL,
  kShoulderR,
  kElbowL,
  kElbowR,
  kWristL,
  kWristR,
  kFingerL,  // end of the fingers
  kFingerR,
  kHipL,
  kHipR,
  kKneeL,
  kKneeR,
  kAnkleL,
  kAnkleR,
  kToeL,  // end of the foot chain
  kToeR,
};
inline constexpr int kNumBodyPoints = 20;

struct SkeletonMap {
  std::string dialect;  // cmu_mb, cmu_max, daz, biovision or generic
  std::array<BodyPoint, kNumBodyPoints> points{};
  // How each point was found, for take.json ("End Site of Head", ...).
  std::array<std::string, kNumBodyPoints> definition{};
  double unit_m = 0;  // metres per unit when the dialect documents it; 0 = unknown

  const BodyPoint& at(BodyPointId id) const { return points[static_cast<std::size_t>(id)]; }
  // The joint definitions as JSON: {"head_top": "End Site of Head", ...}.
  nlohmann::json definitions_json() const;
};

// Finds every body point in the clip. Throws hullcap::Error naming the file and
// the joint names it looked for when a point cannot be found.
SkeletonMap map_skeleton(const BvhClip& clip);

// Body points in the file frame for one global pose.
Eigen::Vector3d body_point(const SkeletonMap& map, const BvhGlobalPose& pose, BodyPointId id);

// Fills a BodyPose in world metres from a global pose, given
// world = scale * world_from_bvh * p + translation. head_forward is the head
// joint's forward axis (+z in the BVH rest pose) in world axes.
BodyPose body_from_pose(const SkeletonMap& map, const BvhGlobalPose& pose, double scale,
                        const Eigen::Matrix3d& world_from_bvh, const Eigen::Vector3d& translation);

}  // namespace hullcap
