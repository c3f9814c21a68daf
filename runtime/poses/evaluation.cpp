#include "runtime/poses/evaluation.hpp"

#include "runtime/core/error.hpp"

#include <algorithm>
#include <cmath>

namespace hullcap {

namespace {

// The horizontal left-right direction of a skeleton (not normalised).
Eigen::Vector2d left_right(const Joints15& j) {
  const auto at = [&](Joint k) -> const Eigen::Vector3d& {
    return j[static_cast<std::size_t>(idx(k))];
  };
  const Eigen::Vector3d v =
      (at(Joint::kShoulderL) - at(Joint::kShoulderR)) + (at(Joint::kHipL) - at(Joint::kHipR));
  return {v.x(), v.y()};
}

// The q-quantile of v (nearest rank); v is reordered.
double quantile(std::vector<double>& v, double q) {
  if (v.empty()) return 0;
  const auto k =
      static_cast<std::size_t>(std::min(v.size() - 1, static_cast<std::size_t>(q * v.size())));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

}  // namespace

void EvalOptions::check() const {
  if (skip_frames < 0) throw Error("eval: skip_frames must be >= 0");
}

EvalReport evaluate(const std::vector<TruthRecord>& truth, const std::vector<PoseRecord>& poses,
                    const EvalOptions& options, const std::string& truth_name,
                    const std::string& poses_name) {
  options.check();
  if (truth.size() != poses.size()) {
    throw Error(fmt::format("{} has {} frames but {} has {}: they must describe the same take",
                            truth_name, truth.size(), poses_name, poses.size()));
  }
  EvalReport rep;
  std::array<double, kNumJoints> sum{};
  std::array<int, kNumJoints> hit50{}, hit100{}, run{};
  double total = 0;
  int total_n = 0, total50 = 0, total100 = 0;
  bool seen_tracking = false;
  std::vector<double> heading;
  double dt = 0;
  if (truth.size() >= 2) dt = truth[1].t - truth[0].t;
  for (std::size_t f = 0; f < truth.size(); ++f) {
    const TruthRecord& tr = truth[f];
    const PoseRecord& po = poses[f];
    if (tr.frame != po.frame) {
      throw Error(fmt::format("{} line {} is frame {} but {} line {} is frame {}", truth_name,
                              f + 1, tr.frame, poses_name, f + 1, po.frame));
    }
    if (!seen_tracking && po.state == TrackState::kTracking) {
      seen_tracking = true;
      rep.first_tracking_s = po.t;
    }
    if (static_cast<int>(f) < options.skip_frames || !tr.in_volume) continue;
    ++rep.frames;
    if (po.state != TrackState::kTracking) ++rep.lost_frames;
    for (int j = 0; j < kNumJoints; ++j) {
      const auto ju = static_cast<std::size_t>(j);
      JointScore& s = rep.joints[ju];
      const bool tracked = po.has_joints && po.tracked[ju];
      if (!tracked) {
        ++s.lost_frames;
        ++run[ju];
        s.longest_lost_s = std::max(s.longest_lost_s, run[ju] * dt);
      } else {
        run[ju] = 0;
      }
      if (!po.has_joints) continue;
      const double e = (po.joints[ju] - tr.joints[ju]).norm() * 1000.0;
      sum[ju] += e;
      ++s.samples;
      if (e <= 50.0) ++hit50[ju];
      if (e <= 100.0) ++hit100[ju];
      total += e;
      ++total_n;
      if (e <= 50.0) ++total50;
      if (e <= 100.0) ++total100;
    }
    if (po.has_joints) {
      const Eigen::Vector2d a = left_right(tr.joints);
      const Eigen::Vector2d b = left_right(po.joints);
      if (a.norm() >= 0.05 && b.norm() >= 0.05) {
        const double c = std::clamp(a.dot(b) / (a.norm() * b.norm()), -1.0, 1.0);
        heading.push_back(std::acos(c) * 180.0 / M_PI);
      }
    }
  }
  rep.heading_frames = static_cast<int>(heading.size());
  rep.heading_median_deg = quantile(heading, 0.5);
  rep.heading_p90_deg = quantile(heading, 0.9);
  for (int j = 0; j < kNumJoints; ++j) {
    const auto ju = static_cast<std::size_t>(j);
    JointScore& s = rep.joints[ju];
    s.mpjpe_mm = s.samples > 0 ? sum[ju] / s.samples : 0.0;
    s.pck50 = rep.frames > 0 ? static_cast<double>(hit50[ju]) / rep.frames : 0.0;
    s.pck100 = rep.frames > 0 ? static_cast<double>(hit100[ju]) / rep.frames : 0.0;
    rep.longest_lost_s = std::max(rep.longest_lost_s, s.longest_lost_s);
  }
  rep.mpjpe_mm = total_n > 0 ? total / total_n : 0.0;
  const double denom = static_cast<double>(rep.frames) * kNumJoints;
  rep.pck50 = denom > 0 ? total50 / denom : 0.0;
  rep.pck100 = denom > 0 ? total100 / denom : 0.0;
  return rep;
}

std::string format_table(const EvalReport& r) {
  std::string out = fmt::format("{:<12} {:>10} {:>8} {:>8} {:>8} {:>10}\n", "joint", "mpjpe_mm",
                                "pck50", "pck100", "lost", "longest_s");
  for (int j = 0; j < kNumJoints; ++j) {
    const JointScore& s = r.joints[static_cast<std::size_t>(j)];
    out += fmt::format("{:<12} {:>10.1f} {:>7.1f}% {:>7.1f}% {:>8} {:>10.2f}\n",
                       kJointNames[static_cast<std::size_t>(j)], s.mpjpe_mm, 100 * s.pck50,
                       100 * s.pck100, s.lost_frames, s.longest_lost_s);
  }
  out += fmt::format("{:<12} {:>10.1f} {:>7.1f}% {:>7.1f}% {:>8} {:>10.2f}\n", "all", r.mpjpe_mm,
                     100 * r.pck50, 100 * r.pck100, r.lost_frames, r.longest_lost_s);
  out += fmt::format("heading error: median {:.1f} deg, p90 {:.1f} deg ({} frames)\n",
                     r.heading_median_deg, r.heading_p90_deg, r.heading_frames);
  return out;
}

}  // namespace hullcap
