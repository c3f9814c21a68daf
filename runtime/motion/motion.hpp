// Motion clips for the virtual studio: a BVH file mapped to our 15 joints
// (plus the extra points a body surface needs), in world metres, z up,
// centred on the capture volume, resampled to the take's frame rate, with a
// procedural warm-up pose in front that the tracker can initialise on.
#pragma once

#include "runtime/core/joints.hpp"
#include "runtime/motion/bvh.hpp"

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace hullcap {

struct MotionOptions {
  std::filesystem::path bvh;  // the clip; empty = default_motion_path()
  double fps = 30;            // frames per second of the result (the clip is resampled)
  double start_s = 0;         // seconds: where in the clip to start
  int frames = -1;            // frames of the result, warm-up included; -1 = to the clip's end
  double scale = 0;           // metres per BVH unit; 0 = per dialect (CMU: 0.056444) or detected
  double height_m = 0;    // metres: rescale the performer to this standing height; 0 = as captured
  double warmup_s = 1.0;  // seconds of procedural warm-up pose before the clip
  // Drop a converter's synthetic T-pose frame 0 (it jumps to frame 1) and the
  // rows some converters blend out of it over (joints turning faster than a
  // performer's: 1200 degrees/s, at most 0.25 s).
  bool skip_rest_frame = true;
  Eigen::Vector3d volume_min{-1, -1, 0};  // metres: capture volume, for BodyPose::in_volume
  Eigen::Vector3d volume_max{1, 1, 2.2};  // metres
  // Throws hullcap::Error naming the bad field.
  void check() const;
};

struct MotionClip {
  double fps = 30;               // frames per second
  std::vector<BodyPose> frames;  // world metres, z up; frame i is at t = i / fps
  int warmup_frames = 0;         // frames [0, warmup_frames) are the procedural warm-up
  // Fractional BVH motion row each frame was sampled at (-1 for warm-up frames).
  std::vector<double> source_frame;
  // The exact BVH -> world mapping (scale, axes, translation, joint
  // definitions, dialect, resampling): enough to recompute the truth from the
  // BVH file. Written into take.json as "transform".
  nlohmann::json transform;
  std::string source;   // the BVH file it came from
  std::string dialect;  // cmu_mb, cmu_max, daz, biovision or generic
  double height_m = 0;  // standing height of the performer (rest pose), metres
};

// Loads, maps, transforms and resamples opts.bvh. Throws hullcap::Error on a
// bad file (file:line) or bad options (field name).
MotionClip load_motion(const MotionOptions& opts);
// Same, from a clip already parsed (opts.bvh is ignored).
MotionClip motion_from_bvh(const BvhClip& clip, const MotionOptions& opts);

// The built-in default clip (data/motion/, shipped with the project).
std::filesystem::path default_motion_path();

// The 15 truth joints of a body pose: the one place truth is defined
// (DESIGN.md: on a CMU skeleton head_top = Head's End Site, neck = Head, ...).
Joints15 truth_from_body(const BodyPose& body);

}  // namespace hullcap
