// Accuracy of estimated poses against ground truth: per-joint MPJPE, PCK at
// 50 and 100 mm, frames lost and the longest loss, matched by frame index.
#pragma once

#include "runtime/poses/poses_io.hpp"

#include <array>
#include <string>
#include <vector>

namespace hullcap {

struct JointScore {
  double mpjpe_mm = 0;        // mean error over frames where the joint has an estimate
  double pck50 = 0;           // fraction of evaluated frames within 50 mm (missing = miss)
  double pck100 = 0;          // fraction within 100 mm
  int lost_frames = 0;        // evaluated frames where the joint is not tracked
  double longest_lost_s = 0;  // longest run of consecutive untracked frames, seconds
  int samples = 0;            // frames with an estimate
};

struct EvalReport {
  std::array<JointScore, kNumJoints> joints{};
  int frames = 0;       // frames evaluated (truth in volume)
  int lost_frames = 0;  // evaluated frames whose state is not "tracking"
  double mpjpe_mm = 0;  // mean over all (frame, joint) estimates
  double pck50 = 0;
  double pck100 = 0;
  double longest_lost_s = 0;    // worst joint
  double first_tracking_s = 0;  // time of the first "tracking" frame
  // The body's heading on the floor: the angle between the truth's and the
  // estimate's left-right directions (shoulder_l - shoulder_r plus hip_l -
  // hip_r, horizontal), degrees, over the evaluated frames with an estimate
  // where both are at least 5 cm long (not lying down).
  int heading_frames = 0;
  double heading_median_deg = 0;
  double heading_p90_deg = 0;
};

struct EvalOptions {
  int skip_frames = 0;  // frames at the start excluded from the score (e.g. a warm-up), count
  void check() const;
};

// Throws hullcap::Error naming both sources when the frame sets differ.
EvalReport evaluate(const std::vector<TruthRecord>& truth, const std::vector<PoseRecord>& poses,
                    const EvalOptions& options, const std::string& truth_name = "truth",
                    const std::string& poses_name = "poses");

// The per-joint table printed by `hullcap eval`.
std::string format_table(const EvalReport& report);

}  // namespace hullcap
