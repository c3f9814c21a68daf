// A synthetic performer for tests and benchmarks of the tracker: a posable
// puppet (BodyPose from a few joint angles) voxelised directly into the sets
// the tracker consumes (solid hull, surface voxels, skin voxels), without
// cameras. Proportions follow the CMU skeletons that drive the studio.
#pragma once

#include "runtime/core/joints.hpp"
#include "runtime/geometry/voxel_grid.hpp"

#include <array>
#include <cstdint>
#include <vector>

namespace hullcap {

// Angles in radians; index 0 = left, 1 = right (the subject's own sides).
struct PuppetParams {
  double height = 1.75;                             // m, standing height (top of the head)
  Eigen::Vector2d position{0, 0};                   // m, root position on the floor
  double yaw = 0;                                   // rad, 0 = facing +x (subject's left = +y)
  std::array<double, 2> arm_abduction{0.2, 0.2};    // rad: 0 = hanging, pi/2 = horizontal sideways
  std::array<double, 2> arm_flexion{0, 0};          // rad: forward raise of the upper arm
  std::array<double, 2> elbow_flexion{0.3, 0.3};    // rad: forearm bent forward / up
  std::array<double, 2> hip_flexion{0, 0};          // rad: thigh swung forward (negative = back)
  std::array<double, 2> hip_abduction{0.08, 0.08};  // rad: legs apart
  std::array<double, 2> knee_flexion{0, 0};         // rad: calf bent backwards
  double neck_flexion = 0;     // rad: head and neck bent forward about the base of the neck
  double head_length = 0.065;  // Head joint to its End Site, / height (the head a capsule along it)
  double head_nod = 0;         // rad: the face turned further down (chin to chest), shape unchanged
  double hip_forward = 0;      // the hip joints ahead of the spine, / height (some skeletons' are)
  double shoulder_forward = 0;  // the shoulder joints ahead of the spine, / height (arms raised)
  double upper_arm = 0.19;      // shoulder to elbow, / height
  double forearm = 0.105;       // elbow to wrist, / height (the hand centre is 0.03 h further)
  std::array<double, 2> foot_point{0,
                                   0};  // rad: toes turned from the floor towards the shank's line
};

BodyPose puppet_pose(const PuppetParams& params);

struct SyntheticSets {
  Occupancy hull;                      // solid body
  std::vector<std::uint32_t> surface;  // occupied voxels with < 26 occupied neighbours (= visible)
  std::vector<std::uint32_t> skin;     // surface voxels on the face (front half) and hands
};

struct VoxeliseOptions {
  bool skin_face = true;
  bool skin_hand_l = true;  // false: the left hand is gloved (not skin)
  bool skin_hand_r = true;
};

// Voxelises the body of pose on grid (round cones around the bones, a head
// sphere, a torso). out's buffers are reused.
void voxelise_body(const BodyPose& pose, const GridSpec& grid, SyntheticSets& out,
                   const VoxeliseOptions& options = {});

}  // namespace hullcap
