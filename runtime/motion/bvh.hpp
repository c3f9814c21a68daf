// Biovision BVH motion files: a parser for the whole format (any hierarchy,
// End Sites, per-joint channel order, CRLF/LF) and forward kinematics in the
// file's own units and axes. Mapping to our 15 joints lives in skeleton.hpp.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace hullcap {

enum class Channel : std::uint8_t {
  kXposition,
  kYposition,
  kZposition,
  kXrotation,
  kYrotation,
  kZrotation,
};

std::string_view channel_name(Channel c);

// One ROOT, JOINT or End Site of the hierarchy.
struct BvhJoint {
  std::string name;                 // End Sites are named "<parent name> End Site"
  int parent = -1;                  // index into BvhClip::joints; -1 for a ROOT
  Eigen::Vector3d offset{0, 0, 0};  // file units, in the parent's frame
  std::vector<Channel> channels;    // in file order (= the order rotations apply in)
  int first_channel = 0;            // column of channels[0] in a motion row
  bool end_site = false;
  int line = 0;  // line of the declaration in the file (1-based)
};

// A parsed file. Joints are in file order, so a parent always precedes its
// children.
struct BvhClip {
  std::vector<BvhJoint> joints;
  int frames = 0;              // motion rows
  double frame_time = 0;       // seconds per row
  int channels = 0;            // values per row (sum over joints)
  std::vector<double> motion;  // frames x channels, row-major; degrees and file units
  std::string file;            // the name used in error messages

  const double* row(int frame) const {
    return motion.data() + static_cast<std::size_t>(frame) * static_cast<std::size_t>(channels);
  }
  // Index of the (non End Site) joint of that exact name, or -1.
  int find(std::string_view name) const;
  std::vector<int> children(int joint) const;
};

// Parses a BVH file. Throws hullcap::Error "<file>:<line>: <what was expected>"
// on malformed input (and "<file>: cannot read" if it cannot be opened).
BvhClip parse_bvh(const std::filesystem::path& path);
// Same, from text in memory; `name` stands for the file in messages.
BvhClip parse_bvh_text(std::string_view text, std::string name);

// Local transform of every joint at one instant: the rotation (from the
// rotation channels, composed in file order) and the translation from the
// parent (the OFFSET, with any position channel replacing its component: the
// files here store absolute root positions even where the root OFFSET is not
// zero).
struct BvhLocalPose {
  std::vector<Eigen::Quaterniond> rotation;
  std::vector<Eigen::Vector3d> translation;
};

// Global (file frame) position and orientation of every joint, End Sites included.
struct BvhGlobalPose {
  std::vector<Eigen::Vector3d> position;
  std::vector<Eigen::Matrix3d> rotation;
};

// The local pose of motion row `frame` (0 <= frame < clip.frames).
void bvh_local_pose(const BvhClip& clip, int frame, BvhLocalPose& out);
// The rest pose: every channel zero (OFFSETs only).
void bvh_rest_pose(const BvhClip& clip, BvhLocalPose& out);
// Forward kinematics: global = parent global * local.
void bvh_forward_kinematics(const BvhClip& clip, const BvhLocalPose& local, BvhGlobalPose& out);
// Convenience: local pose of `frame`, then forward kinematics.
BvhGlobalPose bvh_forward_kinematics(const BvhClip& clip, int frame);

}  // namespace hullcap
