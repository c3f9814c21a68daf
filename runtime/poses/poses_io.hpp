// poses.jsonl: one JSON object per frame with the 15 joints, the tracking
// state and a tracked flag per joint; its reader, and the reader of the
// studio's truth.jsonl (same joint layout). Values in metres, world frame.
#pragma once

#include "runtime/core/joints.hpp"

#include <array>
#include <filesystem>
#include <iosfwd>
#include <string>
#include <vector>

namespace hullcap {

enum class TrackState { kInit, kTracking, kLost };
std::string_view to_string(TrackState s);
TrackState parse_track_state(std::string_view s);  // throws Error

// One line of poses.jsonl. `has_joints` is false while no estimate exists
// (before the first initialisation): the joints are then written as null.
struct PoseRecord {
  int frame = 0;
  double t = 0;  // seconds since the start of the take
  TrackState state = TrackState::kInit;
  bool has_joints = false;
  Joints15 joints = zero_joints();
  std::array<bool, kNumJoints> tracked{};
};

// Deterministic serialisation: fixed key order, coordinates rounded to 1 µm.
std::string to_json_line(const PoseRecord& r);
// Throws hullcap::Error "<where>: <what was expected>".
PoseRecord parse_pose_line(const std::string& line, const std::string& where);
std::vector<PoseRecord> read_poses(const std::filesystem::path& file);

// One line of truth.jsonl: {"frame": i, "t": s, "joints": {...15...}, "in_volume": b}.
struct TruthRecord {
  int frame = 0;
  double t = 0;
  Joints15 joints = zero_joints();
  bool in_volume = true;
};
std::string to_json_line(const TruthRecord& r);
TruthRecord parse_truth_line(const std::string& line, const std::string& where);
std::vector<TruthRecord> read_truth(const std::filesystem::path& file);

}  // namespace hullcap
