#include "actors/tracking/tracker.hpp"

#include "runtime/core/error.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <utility>

namespace hullcap {
namespace {

using Vec3 = Eigen::Vector3d;

Vec3 unit_or(const Vec3& v, const Vec3& fallback) {
  const double n = v.norm();
  return n > 1e-9 ? Vec3(v / n) : fallback;
}

// Component of v orthogonal to the unit vector n, normalised.
Vec3 orthogonal_unit(const Vec3& v, const Vec3& n, const Vec3& fallback) {
  return unit_or(v - v.dot(n) * n, fallback);
}

Vec3& J(Joints15& j, Joint k) { return j[static_cast<std::size_t>(idx(k))]; }
const Vec3& J(const Joints15& j, Joint k) { return j[static_cast<std::size_t>(idx(k))]; }

void require(bool ok, const char* field, const char* what) {
  if (!ok) throw Error(fmt::format("tracker options: {} {}", field, what));
}

}  // namespace

std::string_view to_string(HandsCase c) {
  switch (c) {
    case HandsCase::kNone:
      return "none";
    case HandsCase::kTwoDistinct:
      return "two_distinct";
    case HandsCase::kTwoColliding:
      return "two_colliding";
    case HandsCase::kJoined:
      return "joined";
    case HandsCase::kOne:
      return "one";
  }
  return "none";
}

void TrackerOptions::check() const {
  const auto ratio = [](double v) { return v > 0 && v < 2; };
  require(ratio(head_radius_ratio), "head_radius_ratio", "must be in (0, 2) (of L_stat)");
  require(ratio(torso_length_ratio), "torso_length_ratio", "must be in (0, 2) (of L_stat)");
  require(ratio(torso_radius_ratio), "torso_radius_ratio", "must be in (0, 2) (of L_stat)");
  require(ratio(forearm_ratio), "forearm_ratio", "must be in (0, 2) (of L_stat)");
  require(ratio(arm_ratio), "arm_ratio", "must be in (0, 2) (of L_stat)");
  require(ratio(thigh_ratio), "thigh_ratio", "must be in (0, 2) (of L_stat)");
  require(ratio(calf_ratio), "calf_ratio", "must be in (0, 2) (of L_stat)");
  require(ratio(reach_ratio), "reach_ratio", "must be in (0, 2) (of L_stat)");
  require(ratio(feet_height_ratio), "feet_height_ratio", "must be in (0, 2) (of L_stat)");
  require(head_joint_ratio >= 0 && head_joint_ratio < 0.5, "head_joint_ratio",
          "must be in [0, 0.5) (of L_stat; 0 = head_radius_ratio)");
  require(neck_slab_ratio > 0 && neck_slab_ratio < 0.2, "neck_slab_ratio",
          "must be in (0, 0.2) (of L_stat)");
  require(neck_radius_ratio > 0 && neck_radius_ratio < 0.2, "neck_radius_ratio",
          "must be in (0, 0.2) (of L_stat)");
  require(head_top_below_hull_ratio < 0.1, "head_top_below_hull_ratio",
          "must be below 0.1 (of L_stat; < 0 = head_joint_ratio)");
  require(pelvis_ratio >= 0 && pelvis_ratio < 1, "pelvis_ratio", "must be in [0, 1) (0 = cap)");
  require(hand_to_elbow_ratio >= 0 && hand_to_elbow_ratio < 1, "hand_to_elbow_ratio",
          "must be in [0, 1) (0 = forearm_ratio)");
  require(ankle_height_ratio >= 0 && ankle_height_ratio < 0.2, "ankle_height_ratio",
          "must be in [0, 0.2) (of L_stat)");
  require(foot_clear_ratio >= 0 && foot_clear_ratio < 0.3, "foot_clear_ratio",
          "must be in [0, 0.3) (of L_stat)");
  require(pointed_foot_fraction >= 0 && pointed_foot_fraction < 1, "pointed_foot_fraction",
          "must be in [0, 1) (0 = off)");
  require(pointed_foot_min_tilt >= 0 && pointed_foot_min_tilt < 1.5, "pointed_foot_min_tilt",
          "must be in [0, 1.5) rad");
  require(pointed_toe_end_ratio > 0 && pointed_toe_end_ratio < 0.3, "pointed_toe_end_ratio",
          "must be in (0, 0.3) (of L_stat)");
  require(foot_window_ratio > 0 && foot_window_ratio < 0.3, "foot_window_ratio",
          "must be in (0, 0.3) (of L_stat)");
  require(shoulder_prior_weight >= 0 && shoulder_prior_weight <= 1, "shoulder_prior_weight",
          "must be in [0, 1]");
  require(shoulder_drop_ratio >= 0 && shoulder_drop_ratio < 0.5, "shoulder_drop_ratio",
          "must be in [0, 0.5) (of L_stat)");
  require(shoulder_half_width_ratio > 0 && shoulder_half_width_ratio < 0.5,
          "shoulder_half_width_ratio", "must be in (0, 0.5) (of L_stat)");
  require(shoulder_top_ratio >= 0 && shoulder_top_ratio < 0.1, "shoulder_top_ratio",
          "must be in [0, 0.1) (of L_stat)");
  require(shoulder_extent_max_ratio >= 0 && shoulder_extent_max_ratio < 0.5,
          "shoulder_extent_max_ratio", "must be in [0, 0.5) (of L_stat; 0 = off)");
  require(shoulder_extent_hand_drop_ratio >= 0 && shoulder_extent_hand_drop_ratio < 0.5,
          "shoulder_extent_hand_drop_ratio", "must be in [0, 0.5) (of L_stat; 0 = off)");
  require(shoulder_hung_frames >= 1, "shoulder_hung_frames", "must be >= 1");
  require(arm_min_frames >= 1, "arm_min_frames", "must be >= 1");
  require(shoulder_hung_wait_frames >= 0, "shoulder_hung_wait_frames", "must be >= 0 (0 = off)");
  require(min_head_fill >= 0 && min_head_fill < 1, "min_head_fill", "must be in [0, 1)");
  require(!elbow_ik || shoulder_half_width_ratio > 0, "elbow_ik",
          "needs shoulder_half_width_ratio > 0");
  require(elbow_candidates >= 0 && elbow_candidates <= 360, "elbow_candidates",
          "must be in [0, 360]");
  require(elbow_outward_weight >= 0, "elbow_outward_weight", "must be >= 0");
  require(elbow_outward_score >= 0, "elbow_outward_score", "must be >= 0 (samples per radius)");
  require(elbow_shoulder_shift_ratio >= 0 && elbow_shoulder_shift_ratio < 0.2,
          "elbow_shoulder_shift_ratio", "must be in [0, 0.2) (of L_stat; 0 = off)");
  require(elbow_shoulder_margin >= 0, "elbow_shoulder_margin", "must be >= 0 samples");
  require(torso_section_ratio > 0.2 && torso_section_ratio < 1, "torso_section_ratio",
          "must be in (0.2, 1) (depth / width)");
  require(width_slab_top_ratio >= 0 && width_slab_bottom_ratio > width_slab_top_ratio &&
              width_slab_bottom_ratio < 1,
          "width_slab_bottom_ratio",
          "must exceed width_slab_top_ratio >= 0 and be < 1 (of L_stat)");
  require(recover_perp >= 0 && recover_perp < 0.785, "recover_perp", "must be in [0, pi/4) rad");
  require(width_min_off >= 0 && width_min_off < 0.785, "width_min_off", "must be in [0, pi/4) rad");
  require(width_max_turn >= 0 && width_max_turn <= 1.571, "width_max_turn",
          "must be in [0, pi/2] rad (0 = any turn)");
  require(width_recover_frames >= 0, "width_recover_frames", "must be >= 0 (0 = never)");
  require(width_recover_step > 0 && width_recover_step <= 1.571, "width_recover_step",
          "must be in (0, pi/2] rad");
  require(width_mirror_margin >= 0 && width_mirror_margin <= 1.571, "width_mirror_margin",
          "must be in [0, pi/2] rad");
  require(width_near_best >= 0 && width_near_best <= 1, "width_near_best",
          "must be in [0, 1] (of the residual's range)");
  require(crotch_max_ratio >= 0 && crotch_max_ratio < 1, "crotch_max_ratio",
          "must be in [0, 1) (of L_stat; 0 = no bound)");
  require(warm_init_leg_reach >= 0 && warm_init_leg_reach <= 1, "warm_init_leg_reach",
          "must be in [0, 1] (of the leg's length)");
  require(folded_leg_hip_shift >= 0 && folded_leg_hip_shift < 0.5, "folded_leg_hip_shift",
          "must be in [0, 0.5) (of L_stat; 0 = off)");
  require(warm_init_folded_fit >= 0 && warm_init_folded_fit < 0.2, "warm_init_folded_fit",
          "must be in [0, 0.2) (of L_stat; 0 = off)");
  require(crotch_prior_ratio >= 0 && crotch_prior_ratio < 0.6, "crotch_prior_ratio",
          "must be in [0, 0.6) (of L_stat; 0 = off)");
  require(elbow_guess_weight >= 0, "elbow_guess_weight",
          "must be >= 0 (samples per circle radius)");
  require(collide_continuity_margin >= 0, "collide_continuity_margin", "must be >= 0 m");
  require(init_collide_apart_ratio >= 0 && init_collide_apart_ratio < 1, "init_collide_apart_ratio",
          "must be in [0, 1) (of L_stat; 0 = off)");
  require(arm_swap_margin >= 0, "arm_swap_margin", "must be >= 0 samples");
  require(leg_reset_ratio == 0 || (leg_reset_ratio >= 1 && leg_reset_ratio <= 10),
          "leg_reset_ratio", "must be 0 (off) or in [1, 10] (thigh lengths)");
  require(hip_prior_weight >= 0 && hip_prior_weight <= 1, "hip_prior_weight", "must be in [0, 1]");
  require(hip_forward_max_tilt > 0 && hip_forward_max_tilt <= 1.6, "hip_forward_max_tilt",
          "must be in (0, 1.6] rad");
  require(hip_forward_gap_ratio >= 0 && hip_forward_gap_ratio < 0.2, "hip_forward_gap_ratio",
          "must be in [0, 0.2) (of L_stat)");
  require(hip_forward_slab_ratio > 0 && hip_forward_slab_ratio < 0.2, "hip_forward_slab_ratio",
          "must be in (0, 0.2) (of L_stat)");
  require(hip_forward_max_ratio > 0 && hip_forward_max_ratio < 0.2, "hip_forward_max_ratio",
          "must be in (0, 0.2) (of L_stat)");
  require(foot_plant_frames >= 0 && foot_plant_frames <= 100, "foot_plant_frames",
          "must be in [0, 100] (0 = off)");
  require(foot_still_step > 0 && foot_still_step < 0.5, "foot_still_step",
          "must be in (0, 0.5) m a frame");
  require(joined_feet_width_ratio >= 0 && joined_feet_width_ratio < 0.5, "joined_feet_width_ratio",
          "must be in [0, 0.5) (fraction of L_stat; 0 = off)");
  require(second_body_ratio >= 0 && second_body_ratio <= 1, "second_body_ratio",
          "must be in [0, 1] (of the largest body's voxels; 0 = off)");
  require(foot_plant_rise >= 0, "foot_plant_rise", "must be >= 0 m");
  require(face_normal_min_share >= 0 && face_normal_min_share <= 1, "face_normal_min_share",
          "must be in [0, 1] (of the last frame's face voxels)");
  require(face_normal_share_decay >= 0 && face_normal_share_decay < 1, "face_normal_share_decay",
          "must be in [0, 1) (a frame)");
  require(face_normal_exit_tilt >= 0 && face_normal_exit_tilt <= std::numbers::pi / 2,
          "face_normal_exit_tilt", "must be in [0, pi/2] rad");
  require(hand_head_clearance >= 1 && hand_head_clearance <= 3, "hand_head_clearance",
          "must be in [1, 3] (times R_head)");
  require(foot_plant_footprint_rest >= 0 && foot_plant_footprint_rest <= 1,
          "foot_plant_footprint_rest", "must be in [0, 1] (fraction of the plant's component)");
  require(foot_plant_radius > 0 && foot_plant_radius < 0.5, "foot_plant_radius",
          "must be in (0, 0.5) m");
  require(face_sign_margin >= 0 && face_sign_margin <= 1, "face_sign_margin",
          "must be in [0, 1] (head radii; 0 = off)");
  require(leg_length_quantile >= 0 && leg_length_quantile <= 1, "leg_length_quantile",
          "must be in [0, 1] (0 = off)");
  require(hip_drop_ratio >= 0 && hip_drop_ratio < 0.3, "hip_drop_ratio",
          "must be in [0, 0.3) (of L_stat)");
  require(pelvis_above_crotch_ratio > -0.2 && pelvis_above_crotch_ratio < 0.3,
          "pelvis_above_crotch_ratio", "must be in (-0.2, 0.3) (of L_stat)");
  require(hip_above_crotch_ratio > -0.2 && hip_above_crotch_ratio < 0.3, "hip_above_crotch_ratio",
          "must be in (-0.2, 0.3) (of L_stat)");
  require(hip_half_width_ratio > 0 && hip_half_width_ratio < 0.3, "hip_half_width_ratio",
          "must be in (0, 0.3) (of L_stat)");
  require(facing_max_step > 0 && facing_max_step <= 3.1416, "facing_max_step",
          "must be in (0, pi] rad");
  require(shoulder_surface_ratio >= 0 && shoulder_surface_ratio < 0.2, "shoulder_surface_ratio",
          "must be in [0, 0.2) (of L_stat)");
  require(head_axis_max_step > 0 && head_axis_max_step <= 3.1416, "head_axis_max_step",
          "must be in (0, pi] rad");
  require(epsilon_head > 0, "epsilon_head", "must be > 0 m");
  require(head_max_iterations >= 1, "head_max_iterations", "must be >= 1");
  require(epsilon_torso > 0, "epsilon_torso", "must be > 0 m");
  require(torso_max_iterations >= 1, "torso_max_iterations", "must be >= 1");
  require(min_skin_component >= 1, "min_skin_component", "must be >= 1 voxel");
  require(init_min_skin_component >= 0, "init_min_skin_component", "must be >= 0 voxels (0 = off)");
  require(min_skin_area >= 0, "min_skin_area", "must be >= 0 m^2");
  require(min_component >= 1, "min_component", "must be >= 1 voxel");
  require(cross_ratio >= 0, "cross_ratio", "must be >= 0 (of L_stat; 0 = off)");
  require(reach_slack > 0, "reach_slack", "must be > 0 (fraction)");
  require(warm_reinit_upright_below >= 0 && warm_reinit_upright_below < 1,
          "warm_reinit_upright_below", "must be in [0, 1) (fraction; 0 = off)");
  require(warm_reinit_upright_tilt >= 0 && warm_reinit_upright_tilt <= std::numbers::pi / 2,
          "warm_reinit_upright_tilt", "must be in [0, pi/2] rad");
  require(join_distance > 0, "join_distance", "must be > 0 m");
  require(leg_max_distance > 0, "leg_max_distance", "must be > 0 m");
  require(leg_stray_radius >= 0, "leg_stray_radius", "must be >= 0 m (0 = off)");
  require(hand_prediction >= 0 && hand_prediction <= 1, "hand_prediction", "must be in [0, 1]");
  require(leg_prediction >= 0 && leg_prediction <= 1, "leg_prediction",
          "must be in [0, 1] (of the last frame's motion)");
  require(min_voxels >= 1, "min_voxels", "must be >= 1 voxel");
  require(max_edge_area >= 0, "max_edge_area", "must be >= 0 m^2");
  require(max_face_jump > 0, "max_face_jump", "must be > 0 m");
  require(bone_tolerance > 0, "bone_tolerance", "must be > 0 (fraction)");
  require(reinit_height_ratio >= 0 && reinit_height_ratio <= 1, "reinit_height_ratio",
          "must be in [0, 1] (of the measured body's height; 0 = off)");
  require(face_normal_min_tilt >= 0 && face_normal_min_tilt <= std::numbers::pi / 2,
          "face_normal_min_tilt", "must be in [0, pi/2] (rad; 0 = always the face shell's normal)");
  require(warm_reinit_below >= 0 && warm_reinit_below < 0.5, "warm_reinit_below",
          "must be in [0, 0.5) (of the measured body's stature)");
  require(warm_reinit_above >= 0 && warm_reinit_above < 0.5, "warm_reinit_above",
          "must be in [0, 0.5) (of the measured body's stature)");
  require(reinit_wait_frames >= 0, "reinit_wait_frames", "must be >= 0 (frames)");
  require(init_face_margin >= 0 && init_face_margin < 0.5, "init_face_margin",
          "must be in [0, 0.5) (of L_stat; 0 = the top-most skin component)");
  require(min_stature > 0 && max_stature > min_stature, "min_stature/max_stature",
          "must satisfy 0 < min_stature < max_stature (m)");
  require(max_carry_frames >= 0, "max_carry_frames", "must be >= 0 frames");
  require(refine_frames >= 0, "refine_frames", "must be >= 0 frames");
  require(fps > 0, "fps", "must be > 0 frames/s");
  one_euro.check();
}

Tracker::Tracker(const TrackerOptions& options) : options_(options), filter_(options.one_euro) {
  options_.check();
}

void Tracker::reset() {
  have_track_ = false;
  ever_tracked_ = false;
  frames_since_init_ = 0;
  shoulder_wait_ = 0;
  have_measured_body_ = false;
  known_body_ = false;
  reinit_waited_ = 0;
  filter_.reset();
  face_ = {};
}

void Tracker::set_known_body(const Anthropometry& body) {
  if (!(body.stature > 0)) throw Error("tracker: a known body needs a stature > 0");
  measured_body_ = body;
  have_measured_body_ = true;
  known_body_ = true;
  frames_since_init_ = options_.refine_frames;
  shoulder_wait_ = 0;
}

void Tracker::reserve(const GridSpec& grid) { labeler_.prepare(grid); }

void Tracker::set_body(double stature, bool last) {
  const TrackerOptions& o = options_;
  body_.stature = stature;
  body_.head_radius = o.head_radius_ratio * stature;
  body_.torso_length = o.torso_length_ratio * stature;
  body_.torso_radius = o.torso_radius_ratio * stature;
  body_.forearm = o.forearm_ratio * stature;
  body_.arm = o.arm_ratio * stature;
  body_.thigh = o.thigh_ratio * stature;
  body_.calf = o.calf_ratio * stature;
  body_.reach = o.reach_ratio * stature;
  body_.shoulder_half_width = o.shoulder_half_width_ratio * stature;
  body_.hand_to_elbow = o.hand_to_elbow_ratio > 0 ? o.hand_to_elbow_ratio * stature : body_.forearm;
  if (o.measure_shoulders && !shoulder_widths_.empty()) {
    // A low quantile: the hull only grows a side (an arm held out, a hand on
    // the hip), so the narrowest frames are the nearest to the shoulders.
    // Frames whose arm hangs below the shoulder, when there are enough.
    const bool hung =
        o.shoulder_extent_hand_drop_ratio > 0 &&
        shoulder_widths_hung_.size() >= static_cast<std::size_t>(o.shoulder_hung_frames);
    tmp_widths_ = hung ? shoulder_widths_hung_ : shoulder_widths_;
    const auto q = tmp_widths_.begin() + static_cast<std::ptrdiff_t>(tmp_widths_.size() / 4);
    std::nth_element(tmp_widths_.begin(), q, tmp_widths_.end());
    body_.shoulder_half_width =
        std::clamp(*q - o.shoulder_surface_ratio * stature, 0.04 * stature, 0.2 * stature);
  }
  if (o.measure_arms && arm_frames_ >= o.arm_min_frames) {
    // The pairs' totals at the shoulders' half width (measured above, or the
    // fixed ratio), between the two nearest widths they were scored at.
    const double wr =
        std::clamp(body_.shoulder_half_width / stature, kArmWidths.front(), kArmWidths.back());
    std::size_t w0 = 0;
    while (w0 + 2 < kArmWidths.size() && kArmWidths[w0 + 1] < wr) ++w0;
    const double t = (wr - kArmWidths[w0]) / (kArmWidths[w0 + 1] - kArmWidths[w0]);
    std::array<double, kArmUpper.size() * kArmLower.size()> totals{};
    for (std::size_t i = 0; i < totals.size(); ++i) {
      totals[i] = (1 - t) * static_cast<double>(arm_totals_[w0][i]) +
                  t * static_cast<double>(arm_totals_[w0 + 1][i]);
    }
    // The upper arm and forearm lengths whose elbow circles held the most
    // limb voxels over the refine frames; ties (straight arms say nothing
    // about the split) go to the lengths nearest the fixed ratios.
    int best = -1;
    double best_d = 0;
    for (std::size_t i = 0; i < totals.size(); ++i) {
      const double du = kArmUpper[i / kArmLower.size()] - o.arm_ratio;
      const double dl = kArmLower[i % kArmLower.size()] - o.hand_to_elbow_ratio;
      const double dd = du * du + dl * dl;
      if (best < 0 || totals[i] > totals[static_cast<std::size_t>(best)] ||
          (totals[i] == totals[static_cast<std::size_t>(best)] && dd < best_d)) {
        best = static_cast<int>(i);
        best_d = dd;
      }
    }
    // The fixed ratios' own pair (the nearest candidate) keeps its place
    // unless another holds at least one more sample per frame on average:
    // hull voxels around a straight arm fit a slightly longer pair as well.
    std::size_t fixed = 0;
    double fixed_d = std::numeric_limits<double>::max();
    for (std::size_t i = 0; i < totals.size(); ++i) {
      const double du = kArmUpper[i / kArmLower.size()] - o.arm_ratio;
      const double dl = kArmLower[i % kArmLower.size()] - o.hand_to_elbow_ratio;
      if (du * du + dl * dl < fixed_d) {
        fixed_d = du * du + dl * dl;
        fixed = i;
      }
    }
    auto b = static_cast<std::size_t>(best);
    if (totals[b] < totals[fixed] + arm_frames_) b = fixed;
    body_.arm = kArmUpper[b / kArmLower.size()] * stature;
    body_.hand_to_elbow = kArmLower[b % kArmLower.size()] * stature;
  }
  body_.shoulder_drop = o.shoulder_drop_ratio * stature;
  if (o.measure_shoulder_drop && !shoulder_tops_.empty()) {
    // Per frame the highest hull over the outer quarter of each shoulder's
    // half width (the arm's root, not the neck or the chest).
    const double bin = grid_.voxel_size().x();
    const double half = body_.shoulder_half_width + o.shoulder_surface_ratio * stature;
    const int k0 = static_cast<int>(std::floor(0.75 * half / bin));
    const int k1 = std::min(kShoulderBins - 1, static_cast<int>(std::floor(half / bin)));
    tmp_widths_.clear();
    for (const ShoulderTops& t : shoulder_tops_) {
      for (int side = 0; side < 2; ++side) {
        float top = std::numeric_limits<float>::max();
        for (int k = k0; k <= k1; ++k) {
          top = std::min(top, t[static_cast<std::size_t>(side * kShoulderBins + k)]);
        }
        if (top < std::numeric_limits<float>::max()) tmp_widths_.push_back(top);
      }
    }
    if (tmp_widths_.size() >= 8) {
      // A high quantile: an arm raised over the shoulder only lifts the top.
      const auto q = tmp_widths_.begin() + static_cast<std::ptrdiff_t>(9 * tmp_widths_.size() / 10);
      std::nth_element(tmp_widths_.begin(), q, tmp_widths_.end());
      body_.shoulder_drop =
          std::clamp(*q + o.shoulder_top_ratio * stature, 0.03 * stature, 0.2 * stature);
    }
  }
  body_.pelvis_drop = o.pelvis_ratio > 0 ? o.pelvis_ratio * stature : body_.torso_length;
  body_.hip_drop = body_.pelvis_drop + o.hip_drop_ratio * stature;
  body_.crotch_drop = 0;
  if (o.measure_crotch && !crotch_drops_.empty()) {
    // One of the highest crotches seen (legs together or a coarse hull only
    // lower it), not the highest: a frame's fit can leave the torso axis
    // and see a false gap.
    tmp_widths_ = crotch_drops_;
    const auto q = tmp_widths_.begin() + static_cast<std::ptrdiff_t>(tmp_widths_.size() / 5);
    std::nth_element(tmp_widths_.begin(), q, tmp_widths_.end());
    body_.crotch_drop = o.crotch_max_ratio > 0 ? std::min(*q, o.crotch_max_ratio * stature) : *q;
  } else if (o.measure_crotch && o.crotch_prior_ratio > 0 && last) {
    // None seen over the refine frames: the prior's, once they are over.
    body_.crotch_drop = o.crotch_prior_ratio * stature;
  }
  if (body_.crotch_drop > 0) {
    body_.pelvis_drop = body_.crotch_drop - o.pelvis_above_crotch_ratio * stature;
    body_.hip_drop = body_.crotch_drop - o.hip_above_crotch_ratio * stature;
  }
  body_.hip_forward = 0;
  if (o.measure_hip_forward && hip_forwards_.size() >= 8) {
    const double cap = o.hip_forward_max_ratio * stature;
    body_.hip_forward = std::clamp(median_of(hip_forwards_), -cap, cap);
  }
  body_.neck_drop = 0;
  if (o.neck_crown_margin_ratio >= 0 && crowns_.size() >= 8) {
    body_.neck_drop = std::max(0.0, median_of(crowns_) - o.neck_crown_margin_ratio * stature);
  }
  body_.foot_reach = 0;
  if (o.pointed_foot_fraction > 0 && foot_reaches_.size() >= 8) {
    body_.foot_reach = median_of(foot_reaches_);
  }
  if (o.leg_length_quantile > 0 && body_.crotch_drop > 0 && feet_local_.size() >= 8) {
    const Vec3 hip(body_.hip_drop, o.hip_half_width_ratio * stature, body_.hip_forward);
    tmp_widths_.clear();
    for (const Vec3& f : feet_local_) tmp_widths_.push_back((f - hip).norm());
    const auto q = tmp_widths_.begin() +
                   static_cast<std::ptrdiff_t>(o.leg_length_quantile * (tmp_widths_.size() - 1));
    std::nth_element(tmp_widths_.begin(), q, tmp_widths_.end());
    const double leg = std::clamp(*q, 0.42 * stature, 0.64 * stature);
    body_.thigh = leg * o.thigh_ratio / (o.thigh_ratio + o.calf_ratio);
    body_.calf = leg * o.calf_ratio / (o.thigh_ratio + o.calf_ratio);
  }
  if (o.measure_thigh && body_.crotch_drop > 0 && knees_local_.size() >= 8) {
    const Vec3 hip(body_.hip_drop, o.hip_half_width_ratio * stature, body_.hip_forward);
    tmp_widths_.clear();
    for (const Vec3& k : knees_local_) tmp_widths_.push_back((k - hip).norm());
    const auto q = tmp_widths_.begin() + static_cast<std::ptrdiff_t>(tmp_widths_.size() / 2);
    std::nth_element(tmp_widths_.begin(), q, tmp_widths_.end());
    body_.thigh = std::clamp(*q, 0.18 * stature, 0.32 * stature);
  }
}

double Tracker::median_of(const std::vector<double>& values) {
  tmp_widths_ = values;
  const auto q = tmp_widths_.begin() + static_cast<std::ptrdiff_t>(tmp_widths_.size() / 2);
  std::nth_element(tmp_widths_.begin(), q, tmp_widths_.end());
  return *q;
}

double Tracker::crotch_extent() const {
  // The top of the gap between the legs, seen from the front (voxels
  // projected along D_b2f: legs apart sideways) and from the side (along
  // D_l2r: a stride). In each projection, columns within 3 cm either side
  // of the torso axis are scanned down from below the chest; the first run
  // of empty cells at least 4 cm long, with voxels beside the columns on
  // both sides all along it (the two legs), starts the gap. The highest gap is the
  // crotch. Distance from B along D_t2d; -1 if no gap is seen.
  const double h = body_.stature;
  const double cell = grid_.voxel_size().z();
  const double u0 = 0.2 * h;
  const double u1 = 0.55 * h;
  constexpr int kMaxRows = 256;
  const int rows = std::min(kMaxRows, static_cast<int>(std::ceil((u1 - u0) / cell)));
  constexpr int kMaxCols = 9;
  // Columns within 3 cm of the axis (inside the trunk's depth at any grid).
  const int half_cols = std::clamp(static_cast<int>(std::lround(0.03 / cell)), 1, kMaxCols / 2);
  // A gap at least 4 cm (and two cells) long.
  const int gap = std::max(2, static_cast<int>(std::ceil(0.04 / cell)));
  // [projection][column][row]: 0 = front view (columns along D_l2r), 1 = side view.
  std::array<std::array<std::array<bool, kMaxRows>, kMaxCols>, 2> occ{};
  // [projection][side][row]: voxels beside the columns, on either side (the legs).
  std::array<std::array<std::array<bool, kMaxRows>, 2>, 2> flank{};
  const double inner = (half_cols + 0.5) * cell;
  const double reach = 0.15 * h;  // how far along the projection direction voxels count
  for (const Point3f& pf : pts_) {
    const Vec3 q = pf.cast<double>() - cur_.b;
    const double u = q.dot(cur_.t2d);
    if (u < u0 || u >= u1) continue;
    const auto r = static_cast<std::size_t>((u - u0) / cell);
    if (r >= static_cast<std::size_t>(rows)) continue;
    const double lat = q.dot(cur_.l2r);
    const double fwd = q.dot(cur_.b2f);
    if (std::abs(fwd) <= reach) {
      const long c = std::lround(lat / cell) + half_cols;
      if (c >= 0 && c <= 2 * half_cols) occ[0][static_cast<std::size_t>(c)][r] = true;
      if (std::abs(lat) > inner && std::abs(lat) <= reach) flank[0][lat > 0 ? 1 : 0][r] = true;
    }
    if (std::abs(lat) <= reach) {
      const long c = std::lround(fwd / cell) + half_cols;
      if (c >= 0 && c <= 2 * half_cols) occ[1][static_cast<std::size_t>(c)][r] = true;
      if (std::abs(fwd) > inner && std::abs(fwd) <= reach) flank[1][fwd > 0 ? 1 : 0][r] = true;
    }
  }
  double best = -1;
  for (std::size_t v = 0; v < 2; ++v) {
    for (int ci = 0; ci <= 2 * half_cols; ++ci) {
      const auto& col = occ[v][static_cast<std::size_t>(ci)];
      if (!col[0]) continue;  // the column must start inside the trunk
      int empty = 0;
      for (int r = 1; r < rows; ++r) {
        empty = col[static_cast<std::size_t>(r)] ? 0 : empty + 1;
        if (empty == gap) {
          // A gap between the legs has a leg on either side of it all along;
          // the torso axis leaving the body (a bad fit, a bend) does not.
          const int top = r - gap + 1;
          bool legs = true;
          for (int k = top; k <= r; ++k) {
            const auto uk = static_cast<std::size_t>(k);
            legs = legs && flank[v][0][uk] && flank[v][1][uk];
          }
          const double u = u0 + top * cell;
          if (legs && (best < 0 || u < best)) best = u;
          break;
        }
      }
    }
  }
  return best;
}

double Tracker::shoulder_extent(double* hung) const {
  // The hull's half width across the torso at the shoulders' height: in a
  // slab about the shoulder prior's height, the lateral run of occupied
  // voxels from the torso axis outwards on each side, to the first gap
  // (an arm held away or a hand beyond it is not the shoulder).
  const double h = body_.stature;
  const double drop = body_.shoulder_drop;
  const double slab = std::max(0.015 * h, grid_.voxel_size().z());
  const double depth = 0.12 * h;
  const double bin = grid_.voxel_size().x();
  constexpr int kBins = 64;
  std::array<std::array<bool, kBins>, 2> occ{};
  for (const Point3f& pf : pts_) {
    const Vec3 q = pf.cast<double>() - cur_.b;
    if (std::abs(q.dot(cur_.t2d) - drop) > slab || std::abs(q.dot(cur_.b2f)) > depth) continue;
    const double lat = q.dot(cur_.l2r);
    const int k = static_cast<int>(std::floor(std::abs(lat) / bin));
    if (k < kBins) occ[lat > 0 ? 1 : 0][static_cast<std::size_t>(k)] = true;
  }
  // A side whose run goes on past the widest shoulders holds an arm held
  // out (a T pose): the other side alone, or nothing this frame.
  const double widest = options_.shoulder_extent_max_ratio * h;
  double sum = 0;
  double sum_hung = 0;
  int sides = 0;
  int sides_hung = 0;
  for (std::size_t s = 0; s < occ.size(); ++s) {
    const auto& side = occ[s];
    int k = 0;
    while (k < kBins && side[static_cast<std::size_t>(k)]) ++k;
    if (k == 0) return -1;  // no torso there
    if (k == kBins || (widest > 0 && k * bin > widest)) continue;
    sum += k * bin;
    ++sides;
    // An arm held out or up runs through the slab: a side whose hand hangs
    // well below the shoulder shows the shoulder's own width.
    const Vec3& hand = J(cur_.j, s == 1 ? Joint::kHandR : Joint::kHandL);
    if ((hand - cur_.b).dot(cur_.t2d) >= drop + options_.shoulder_extent_hand_drop_ratio * h) {
      sum_hung += k * bin;
      ++sides_hung;
    }
  }
  if (hung != nullptr) *hung = sides_hung > 0 ? sum_hung / sides_hung : -1;
  return sides > 0 ? sum / sides : -1;
}

void Tracker::shoulder_tops(ShoulderTops& out) const {
  // Per lateral bin on each side of the torso axis, the highest hull voxel
  // (its drop below B along D_t2d) near the torso's plane, between the head
  // and the chest.
  out.fill(std::numeric_limits<float>::max());
  const double h = body_.stature;
  const double depth = 0.05 * h;
  const double bin = grid_.voxel_size().x();
  for (const Point3f& pf : pts_) {
    const Vec3 q = pf.cast<double>() - cur_.b;
    const double drop = q.dot(cur_.t2d);
    if (drop < 0.02 * h || drop > 0.25 * h || std::abs(q.dot(cur_.b2f)) > depth) continue;
    const double lat = q.dot(cur_.l2r);
    const int k = static_cast<int>(std::floor(std::abs(lat) / bin));
    if (k >= kShoulderBins) continue;
    float& t = out[static_cast<std::size_t>((lat > 0 ? 1 : 0) * kShoulderBins + k)];
    t = std::min(t, static_cast<float>(drop));
  }
}

// ---------------------------------------------------------------- input ---

bool Tracker::load(const TrackerInput& in, PoseResult& out) {
  grid_ = in.grid;
  voxel_size_ = grid_.voxel_size();
  ids_.clear();
  hull_ = options_.use_hull ? in.hull : nullptr;
  if (options_.use_hull && in.hull != nullptr) {
    HULLCAP_CHECK(in.hull->spec() == in.grid, "tracker input: hull grid differs from input grid");
    const auto& words = in.hull->words();
    for (std::size_t w = 0; w < words.size(); ++w) {
      std::uint64_t bits = words[w];
      while (bits != 0) {
        ids_.push_back(
            static_cast<std::uint32_t>(w * 64 + static_cast<unsigned>(std::countr_zero(bits))));
        bits &= bits - 1;
      }
    }
  } else {
    ids_.assign(in.visible.begin(), in.visible.end());
  }
  voxel_centres(grid_, ids_, pts_);
  active_.assign(ids_.size(), 1);
  cameras_.assign(in.cameras.begin(), in.cameras.end());
  skin_ids_.assign(in.skin.begin(), in.skin.end());
  voxel_centres(grid_, skin_ids_, skin_pts_);
  {
    // Skin blobs are visible surface: their voxel count scales with the
    // area of a voxel face, so the noise threshold is an area.
    const Eigen::Vector3d vs = grid_.voxel_size();
    min_skin_voxels_ = static_cast<std::size_t>(std::max<double>(
        options_.min_skin_component, std::round(options_.min_skin_area / (vs.x() * vs.y()))));
  }
  out.active_voxels = static_cast<int>(ids_.size());

  if (static_cast<int>(ids_.size()) < options_.min_voxels) {
    out.reason = "too few voxels (nobody in the volume)";
    reinit_waited_ = options_.reinit_wait_frames;  // whoever comes in next may be shorter
    return false;
  }
  // Voxels on the box's side or top faces: the person is cut by the volume.
  int edge = 0;
  float top = -std::numeric_limits<float>::max();
  const auto nx = static_cast<std::uint32_t>(grid_.nx);
  const auto ny = static_cast<std::uint32_t>(grid_.ny);
  const auto nz = static_cast<std::uint32_t>(grid_.nz);
  for (std::size_t k = 0; k < ids_.size(); ++k) {
    const std::uint32_t i = ids_[k];
    const std::uint32_t x = i % nx;
    const std::uint32_t r = i / nx;
    const std::uint32_t y = r % ny;
    const std::uint32_t z = r / ny;
    edge += (x == 0 || y == 0 || x + 1 == nx || y + 1 == ny || z + 1 == nz) ? 1 : 0;
    top = std::max(top, pts_[k].z());
  }
  const Eigen::Vector3d evs = grid_.voxel_size();
  if (edge * evs.x() * evs.z() > options_.max_edge_area) {
    out.reason = "person at the edge of the volume";
    return false;
  }
  if (options_.second_body_ratio > 0) {
    // A second body: another hull component at least second_body_ratio of
    // the largest and standing at least min_stature tall. The paper
    // tracks one person; with two, the hands, legs and head would be taken
    // from either.
    // Labelling the whole hull costs more than the rest of the frame: only
    // when enough of it lies more than 0.5 m across the floor from the
    // tracked pelvis (from the hull's centre before a track), as a second
    // body of that size would.
    Eigen::Vector2f c = Eigen::Vector2f::Zero();
    if (have_track_) {
      c = prev_.p.head<2>().cast<float>();
    } else {
      for (const Point3f& q : pts_) c += q.head<2>();
      c /= static_cast<float>(pts_.size());
    }
    std::size_t far = 0;
    for (const Point3f& q : pts_) far += (q.head<2>() - c).squaredNorm() > 0.25F ? 1 : 0;
    const bool wide = static_cast<double>(far) >=
                      0.5 * options_.second_body_ratio * static_cast<double>(pts_.size());
    if (wide) {
      labeler_.label(grid_, ids_, comps_, static_cast<std::size_t>(options_.min_component));
    }
    if (wide && comps_.count() >= 2 &&
        static_cast<double>(comps_.size(1)) >=
            options_.second_body_ratio * static_cast<double>(comps_.size(0))) {
      float lo = std::numeric_limits<float>::max();
      float hi = -lo;
      for (std::uint32_t m : comps_.component(1)) {
        lo = std::min(lo, pts_[m].z());
        hi = std::max(hi, pts_[m].z());
      }
      if (hi - lo >= options_.min_stature) {
        out.reason = "two people in the volume (a second body)";
        return false;
      }
    }
  }
  stature_now_ = static_cast<double>(top) + 0.5 * grid_.voxel_size().z() - grid_.min.z();
  return true;
}

// --------------------------------------------------------- set helpers ---

void Tracker::gather_sphere(const Vec3& c, double r, std::vector<std::uint32_t>& out) const {
  out.clear();
  const Point3f cf = c.cast<float>();
  const auto r2 = static_cast<float>(r * r);
  for (std::size_t k = 0; k < pts_.size(); ++k) {
    if (active_[k] != 0 && (pts_[k] - cf).squaredNorm() <= r2) {
      out.push_back(static_cast<std::uint32_t>(k));
    }
  }
}

void Tracker::deactivate(std::span<const std::uint32_t> members) {
  for (std::uint32_t k : members) active_[k] = 0;
}

Eigen::Vector3d Tracker::centroid_of(std::span<const std::uint32_t> members) const {
  if (members.empty()) return Vec3::Zero();
  Vec3 s = Vec3::Zero();
  for (std::uint32_t k : members) s += pts_[k].cast<double>();
  return s / static_cast<double>(members.size());
}

Inertia Tracker::inertia_of(std::span<const std::uint32_t> members) const {
  tmp_pts_.clear();
  for (std::uint32_t k : members) tmp_pts_.push_back(pts_[k]);
  return inertia(tmp_pts_);
}

void Tracker::component_containing(std::span<const std::uint32_t> members, const Vec3& p,
                                   std::vector<std::uint32_t>& out) {
  out.clear();
  if (members.empty()) return;
  tmp_ids_.clear();
  for (std::uint32_t k : members) tmp_ids_.push_back(ids_[k]);
  labeler_.label(grid_, tmp_ids_, comps_);
  // The component holding the member nearest to p.
  std::size_t best = 0;
  float best_d = std::numeric_limits<float>::max();
  const Point3f q = p.cast<float>();
  for (std::size_t c = 0; c < comps_.count(); ++c) {
    for (std::uint32_t m : comps_.component(c)) {
      const float d = (pts_[members[m]] - q).squaredNorm();
      if (d < best_d) {
        best_d = d;
        best = c;
      }
    }
  }
  for (std::uint32_t m : comps_.component(best)) out.push_back(members[m]);
  std::sort(out.begin(), out.end());
}

void Tracker::forearm_set(const Vec3& hand, std::vector<std::uint32_t>& out) {
  gather_sphere(hand, body_.forearm, set_e_);
  component_containing(set_e_, hand, out);
}

Eigen::Vector3d Tracker::elbow_from(std::span<const std::uint32_t> farm, const Vec3& hand) const {
  const double len = body_.hand_to_elbow;
  if (farm.size() < 3) return hand - Vec3::UnitZ() * len;
  const Inertia in = inertia_of(farm);
  Vec3 axis = in.principal();
  if (axis.dot(in.centroid - hand) < 0) axis = -axis;
  return hand + axis * len;
}

// ----------------------------------------------------------------- head ---

Eigen::Vector3d Tracker::face_direction(const Vec3& face_c, const Vec3& head_c, const Vec3& axis,
                                        const Vec3& ref, bool* from_centroid) const {
  // The paper's D_b2f = Cog(V_face) - C is a few centimetres long when the
  // face is seen with the front of the neck (its centroid then lies below C
  // more than in front of it), so its direction orthogonal to the head axis
  // is noise. The visible face is a shell on the front of the head: the
  // axis of its least inertia is its normal, i.e. back-to-front; the
  // centroid offset only gives its sign at initialisation.
  const bool init = !have_track_;
  const Vec3 paper = orthogonal_unit(face_c - head_c, axis, orthogonal_unit(ref, axis, prev_.b2f));
  if (!options_.face_normal || new_face_all_.size() < 8) return paper;
  const Inertia fi = inertia(new_face_all_);
  if (fi.eigenvalues[1] < 1.5 * fi.eigenvalues[2]) return paper;  // not a shell
  // A face looking down (or up) has its shell's normal along the head axis:
  // what lies across the axis is noise, and the centroid's offset is the
  // better direction.
  const double tilt = !init && prev_.face_centroid
                          ? std::max(options_.face_normal_min_tilt, options_.face_normal_exit_tilt)
                          : options_.face_normal_min_tilt;
  const bool shrunk = !init && options_.face_normal_min_share > 0 &&
                      static_cast<double>(new_face_all_.size()) <
                          options_.face_normal_min_share * prev_.face_voxels;
  // A face much smaller than the last frame's (half hidden, turned away):
  // neither its shell's normal nor its centroid says much; the heading holds.
  if (shrunk) return orthogonal_unit(ref, axis, paper);
  if (options_.face_normal_min_tilt > 0 && std::abs(fi.axes.col(2).dot(axis)) > std::cos(tilt)) {
    *from_centroid = true;
    return paper;
  }
  Vec3 n = orthogonal_unit(fi.axes.col(2), axis, paper);
  // Sign: while tracking, the face centroid's side of the head centre when
  // it lies clearly on one (face_sign_margin), else the previous direction
  // (a body does not turn half-way round in a frame, but a stale previous
  // direction would flip a fast turn's); the centroid direction at
  // initialisation.
  const double front = (face_c - head_c).dot(n);
  if (!init && options_.face_sign_margin > 0 &&
      std::abs(front) > options_.face_sign_margin * body_.head_radius) {
    if (front < 0) n = -n;
    return n;
  }
  if (n.dot(init ? paper : orthogonal_unit(ref, axis, paper)) < 0) n = -n;
  return n;
}

bool Tracker::fit_head(bool init, PoseResult& out) {
  labeler_.label(grid_, skin_ids_, comps_, min_skin_voxels_);
  if (comps_.count() == 0) {
    out.reason = "no skin component (face not seen)";
    return false;
  }
  int face = -1;
  if (init) {
    // Section 5: the face is the top-most skin component.
    float best_top = -std::numeric_limits<float>::max();
    face_tops_.clear();
    for (std::size_t c = 0; c < comps_.count(); ++c) {
      float top = -std::numeric_limits<float>::max();
      for (std::uint32_t m : comps_.component(c)) top = std::max(top, skin_pts_[m].z());
      face_tops_.push_back(top);
      if (top > best_top) {
        best_top = top;
        face = static_cast<int>(c);
      }
    }
    // A hand raised to the head's height is as high: of the components
    // whose top lies within init_face_margin of the highest, the largest
    // (a face and its neck show more skin than a hand).
    if (options_.init_face_margin > 0) {
      const auto margin = static_cast<float>(options_.init_face_margin * body_.stature);
      std::size_t best_size = 0;
      for (std::size_t c = 0; c < comps_.count(); ++c) {
        if (face_tops_[c] < best_top - margin) continue;
        if (comps_.size(c) > best_size) {
          best_size = comps_.size(c);
          face = static_cast<int>(c);
        }
      }
    }
  } else {
    face = nearest_component(comps_, skin_pts_, face_.points);
  }
  if (face < 0) {
    out.reason = "no face component";
    return false;
  }
  face_comp_ = face;
  new_face_.points.clear();
  const auto members = comps_.component(static_cast<std::size_t>(face));
  Vec3 face_c = Vec3::Zero();
  for (std::uint32_t m : members) face_c += skin_pts_[m].cast<double>();
  face_c /= static_cast<double>(members.size());
  // Keep at most 64 face points for the next frame's nearest-component test.
  const std::size_t stride = std::max<std::size_t>(1, members.size() / 64);
  for (std::size_t k = 0; k < members.size(); k += stride) {
    new_face_.points.push_back(skin_pts_[members[k]]);
  }
  new_face_all_.clear();
  for (std::uint32_t m : members) new_face_all_.push_back(skin_pts_[m]);
  new_face_.centroid = face_c;
  if (init) {
    if (face_c.z() < 0.7 * body_.stature + grid_.min.z()) {
      out.reason = "face too low for the initialisation pose";
      return false;
    }
  } else if ((face_c - face_.centroid).norm() > options_.max_face_jump) {
    out.reason = "face jumped";
    return false;
  }

  // Section 4.1: sphere fitting from the face centroid.
  Vec3 c = face_c;
  int it = 0;
  for (; it < options_.head_max_iterations; ++it) {
    gather_sphere(c, body_.head_radius, set_a_);
    if (set_a_.empty()) break;
    const Vec3 next = centroid_of(set_a_);
    const double step = (next - c).norm();
    c = next;
    if (step < options_.epsilon_head) {
      ++it;
      break;
    }
  }
  out.head_iterations = it;
  gather_sphere(c, body_.head_radius, set_a_);
  if (static_cast<int>(set_a_.size()) < options_.min_component) {
    out.reason = "head sphere holds no voxels";
    return false;
  }
  if (init && options_.use_hull && options_.min_head_fill > 0) {
    // A head fills its sphere; a raised hand taken for the face does not.
    const Eigen::Vector3d vs = grid_.voxel_size();
    const double r = body_.head_radius;
    const double fill =
        static_cast<double>(set_a_.size()) * vs.prod() / (4.0 / 3.0 * 3.14159265358979 * r * r * r);
    if (fill < options_.min_head_fill) {
      out.reason = "top skin blob is not a head (hands above the head?)";
      return false;
    }
  }
  const Inertia in = inertia_of(set_a_);
  const Vec3 ref = init ? Vec3::UnitZ() : prev_.head_axis;
  Vec3 axis = in.principal();
  // A nearly round set has no reliable principal axis: keep the reference.
  if (in.eigenvalues[0] < 1.1 * in.eigenvalues[1]) axis = ref;
  if (axis.dot(ref) < 0) axis = -axis;
  // Nor does one whose axis turns faster than a head can (a head sphere
  // holding the top of the shoulders or a raised arm leans its axis towards
  // them): the face direction, orthogonalised to it, would spin.
  if (axis.dot(ref) < std::cos(options_.head_axis_max_step)) axis = ref;
  // The neck slab and the crown lie within this of C: one pass over the
  // active voxels gathers both.
  const double r0 = body_.head_radius;
  const double r1 = r0 + options_.neck_slab_ratio * body_.stature;
  const double rad = options_.neck_radius_ratio * body_.stature;
  const double crown_reach = 1.5 * r0;
  const double crown_side = 0.5 * r0;
  if (options_.head_axis_from_neck || options_.head_top_below_hull_ratio >= 0) {
    const double near = std::max(options_.head_axis_from_neck ? std::hypot(r1, rad) : 0.0,
                                 std::hypot(crown_reach, crown_side));
    gather_sphere(c, 1.01 * near, near_head_);
  }
  if (options_.head_axis_from_neck) {
    // The neck slab below the sphere, around the reference axis.
    Vec3 sum = Vec3::Zero();
    int n = 0;
    for (std::uint32_t k : near_head_) {
      const Vec3 d = pts_[k].cast<double>() - c;
      const double along = -d.dot(ref);
      if (along < r0 || along > r1) continue;
      if ((d + along * ref).squaredNorm() > rad * rad) continue;
      sum += pts_[k].cast<double>();
      ++n;
    }
    if (n >= options_.min_component) {
      const Vec3 up = unit_or(c - sum / n, ref);
      if (up.dot(ref) >= std::cos(options_.head_axis_max_step)) axis = up;
    }
  }
  cur_.head_centre = c;
  cur_.head_axis = axis;
  // The paper's T and B are where the sphere meets the axis; the truth's head
  // joints lie inside the head (see README), at head_joint_ratio * L.
  const double rj =
      options_.head_joint_ratio > 0 ? options_.head_joint_ratio * body_.stature : body_.head_radius;
  J(cur_.j, Joint::kHeadTop) = c + axis * rj;
  crown_ = 0;
  if (options_.head_top_below_hull_ratio >= 0) {
    // The crown: the highest active voxel along the axis near it, in a
    // sphere larger than the head's (a long head pokes out of R_head).
    double top = 0;
    for (std::uint32_t k : near_head_) {
      const Vec3 d = pts_[k].cast<double>() - c;
      const double along = d.dot(axis);
      if (along <= top || along > crown_reach ||
          (d - along * axis).squaredNorm() > crown_side * crown_side) {
        continue;
      }
      top = along;
    }
    const double half_voxel = 0.5 * grid_.voxel_size().z();
    J(cur_.j, Joint::kHeadTop) =
        c + axis * (top + half_voxel - options_.head_top_below_hull_ratio * body_.stature);
    crown_ = top + half_voxel;
  }
  // B, the torso's anchor, where the body's ratios and measured drops are
  // taken from; the neck joint (the skeleton's Head joint) as far below the
  // head centre as the crown lies above it, once that is measured.
  cur_.b = c - axis * rj;
  J(cur_.j, Joint::kNeck) = body_.neck_drop > 0 ? Vec3(c - axis * body_.neck_drop) : cur_.b;
  cur_.face_offset = face_c - c;
  cur_.b2f =
      face_direction(face_c, c, axis, init ? Vec3(face_c - c) : prev_.b2f, &out.face_centroid);
  cur_.face_centroid = out.face_centroid;
  // The face's size to compare the next with: this frame's, or the last
  // one's shrunk by face_normal_share_decay when this one is smaller (a face
  // that stays small becomes the reference in a few frames); at an
  // initialisation this frame's (the last track's face may be someone else's).
  const auto face_n = static_cast<double>(new_face_all_.size());
  cur_.face_voxels =
      init ? face_n : std::max(face_n, options_.face_normal_share_decay * prev_.face_voxels);
  deactivate(set_a_);
  return true;
}

// ---------------------------------------------------------------- torso ---

bool Tracker::fit_torso(bool init, PoseResult& out) {
  const Vec3 b = cur_.b;
  set_b_.clear();
  for (std::size_t k = 0; k < pts_.size(); ++k) {
    if (active_[k] != 0) set_b_.push_back(static_cast<std::uint32_t>(k));
  }
  Vec3 d = init ? unit_or(centroid_of(set_b_) - b, -Vec3::UnitZ())
                : unit_or(prev_.p - prev_.b, -Vec3::UnitZ());
  int it = 0;
  for (; it < options_.torso_max_iterations; ++it) {
    const Cylinder cyl{b, d, body_.torso_length, body_.torso_radius};
    set_c_.clear();
    for (std::uint32_t k : set_b_) {
      if (cyl.contains(pts_[k].cast<double>())) set_c_.push_back(k);
    }
    set_b_.swap(set_c_);
    if (set_b_.empty()) break;
    const Vec3 cog = centroid_of(set_b_);
    // The paper's stop test (centroid near the axis of the cylinder used);
    // the axis then follows the centroid so that the test can be met with
    // the cap anchored at B (see README).
    const double off = cyl.distance_to_axis(cog);
    d = unit_or(cog - b, d);
    if (off < options_.epsilon_torso) {
      ++it;
      break;
    }
  }
  out.torso_iterations = it;
  if (static_cast<int>(set_b_.size()) < options_.min_component) {
    out.reason = "torso cylinder holds no voxels";
    return false;
  }
  cur_.t2d = d;
  cur_.p = b + d * body_.torso_length;
  J(cur_.j, Joint::kPelvis) = b + d * body_.pelvis_drop;
  cur_.b2f = orthogonal_unit(cur_.b2f, d, prev_.b2f);
  out.face_b2f = cur_.b2f;
  bool spread_axis = false;
  // The torso's widest spread across its axis (its left-right line, however
  // weak), for the chest widths' mirror check.
  Vec3 spread_l2r = Vec3::Zero();
  if (options_.torso_depth_axis) {
    // A torso is wider than deep: the least-spread direction of the torso
    // voxels across the torso axis is back-to-front, steadier than the face
    // shell's normal; the face gives its sign.
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    const Vec3 cog = centroid_of(set_b_);
    for (std::uint32_t k : set_b_) {
      Vec3 q = pts_[k].cast<double>() - cog;
      q -= q.dot(d) * d;
      cov += q * q.transpose();
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
    // Eigenvalues ascending: [0] ~ 0 along d, [1] depth, [2] width.
    const double depth = es.eigenvalues()[1];
    const double width = es.eigenvalues()[2];
    if (width > depth) spread_l2r = es.eigenvectors().col(2);
    out.torso_spread = depth > 0 ? width / depth : 0;
    if (width > options_.torso_anisotropy * depth) {
      spread_axis = true;
      Vec3 n = orthogonal_unit(es.eigenvectors().col(1), d, cur_.b2f);
      if (n.dot(cur_.b2f) < 0) n = -n;
      cur_.b2f = n;
    }
  }
  if (!options_.torso_width_heading || cameras_.empty() ||
      (spread_axis && options_.width_weak_only)) {
    cur_.width_pending_n = 0;
  } else {
    Vec3 l2r;
    const Vec3 ref = init ? cur_.b2f : orthogonal_unit(prev_.b2f, d, cur_.b2f);
    if (width_heading(d, d.cross(ref), spread_l2r, &l2r)) {
      Vec3 n = unit_or(l2r.cross(d), cur_.b2f);
      if (n.dot(cur_.b2f) < 0) n = -n;
      cur_.b2f = n;
      out.width_heading = true;
    }
  }
  cur_.facing_held = 0;
  if (!init) {
    // A body turns a few degrees per frame: a larger turn is a sign taken
    // from a reference nearly orthogonal to the fit, or a bad fit.
    const Vec3 before = orthogonal_unit(prev_.b2f, d, cur_.b2f);
    const double c = cur_.b2f.dot(before);
    const double lim = std::cos(options_.facing_max_step);
    if (c < lim) {
      // Held back on the frame before as well, and this fit within a step
      // of that one's: the fits follow a turn faster than the previous
      // direction could (a spin), so the held direction is the stale one.
      const Vec3 last = orthogonal_unit(prev_.b2f_fit, d, cur_.b2f);
      const double a = cur_.b2f.dot(last);
      if (options_.facing_recover && prev_.facing_held > 0 && std::abs(a) >= lim &&
          !(options_.recover_perp > 0 && !spread_axis &&
            std::abs(c) < std::sin(options_.recover_perp))) {
        // Its sign: the face lies in front of the head's centre (the fits'
        // signs came from the stale direction), else that fit's.
        out.facing_fix = 3;
        const double front = cur_.face_offset.dot(cur_.b2f);
        const double margin = options_.face_sign_margin * body_.head_radius;
        const bool by_face = margin > 0 && std::abs(front) > margin;
        if (by_face ? front < 0 : (options_.recover_sign_from_held ? c < 0 : a < 0)) {
          cur_.b2f = -cur_.b2f;
        }
      } else {
        out.facing_fix = -c >= lim ? 1 : 2;
        cur_.b2f_fit = cur_.b2f;
        cur_.b2f = -c >= lim ? Vec3(-cur_.b2f) : before;
        if (out.facing_fix == 2) cur_.facing_held = prev_.facing_held + 1;
      }
    }
  }
  if (out.facing_fix != 2) cur_.b2f_fit = cur_.b2f;
  cur_.l2r = unit_or(d.cross(cur_.b2f), prev_.l2r);
  deactivate(set_b_);
  return true;
}

void section_axes(std::span<const double> psi, std::span<const double> widths, double depth_ratio,
                  double near_best, std::vector<double>& out) {
  // w^2 / 4 = C (1 + k cos 2 (psi - theta)) with k = (1 - r^2) / (1 + r^2):
  // C by least squares for each theta over half a turn in 1-degree steps,
  // then the local minima of the residual within near_best of its range
  // above the best, each refined by a parabola through its neighbours.
  out.clear();
  const std::size_t m = std::min(psi.size(), widths.size());
  if (m < 2) return;
  const double kk = (1 - depth_ratio * depth_ratio) / (1 + depth_ratio * depth_ratio);
  constexpr int kSteps = 180;
  constexpr double kPi = 3.14159265358979;
  std::array<double, kSteps> res{};
  for (int t = 0; t < kSteps; ++t) {
    const double th = kPi * t / kSteps;
    double ym = 0, mm = 0;
    for (std::size_t i = 0; i < m; ++i) {
      const double mi = 1 + kk * std::cos(2 * (psi[i] - th));
      ym += 0.25 * widths[i] * widths[i] * mi;
      mm += mi * mi;
    }
    const double c0 = ym / mm;
    double r = 0;
    for (std::size_t i = 0; i < m; ++i) {
      const double e = 0.25 * widths[i] * widths[i] - c0 * (1 + kk * std::cos(2 * (psi[i] - th)));
      r += e * e;
    }
    res[static_cast<std::size_t>(t)] = r;
  }
  const auto [lo, hi] = std::minmax_element(res.begin(), res.end());
  const double rmin = *lo;
  const double rmax = *hi;
  // A residual flat in theta (a round section seen from evenly spread
  // directions) places no axis.
  if (rmax - rmin <= 1e-9 * rmax) return;
  for (int t = 0; t < kSteps; ++t) {
    const double r = res[static_cast<std::size_t>(t)];
    const double rp = res[static_cast<std::size_t>((t + kSteps - 1) % kSteps)];
    const double rn = res[static_cast<std::size_t>((t + 1) % kSteps)];
    if (r > rp || r > rn || r > rmin + near_best * (rmax - rmin)) continue;
    const double den = rp - 2 * r + rn;
    const double off = den > 0 ? 0.5 * (rp - rn) / den : 0;
    out.push_back(kPi * (t + std::clamp(off, -0.5, 0.5)) / kSteps);
  }
}

bool pick_by_spread(std::span<const double> axes, double spread, double mirror_margin,
                    double* out) {
  if (axes.size() < 2) return false;
  double best = 4, second = 4, best_th = 0;  // angles between lines, in [0, pi/2]
  for (const double th : axes) {
    const double a = std::acos(std::min(1.0, std::abs(std::cos(th - spread))));
    if (a < best) {
      second = best;
      best = a;
      best_th = th;
    } else if (a < second) {
      second = a;
    }
  }
  if (second - best < mirror_margin) return false;
  *out = best_th;
  return true;
}

bool pick_section_axis(std::span<const double> axes, double ref, std::optional<double> spread,
                       double max_turn, double mirror_margin, double* out) {
  // Axes are lines: |cos| of the angle between two is their nearness.
  double best_cos = -1;
  double second_cos = -1;
  double best_th = 0;
  for (const double th : axes) {
    const double c = std::abs(std::cos(th - ref));
    if (c > best_cos) {
      second_cos = best_cos;
      best_cos = c;
      best_th = th;
    } else if (c > second_cos) {
      second_cos = c;
    }
  }
  if (best_cos < 0) return false;
  if (spread && axes.size() >= 2) {
    // Of a mirror pair, the torso voxels' own widest spread, weak as it is
    // where the widths are used, lies nearer the true axis: a candidate
    // nearer the reference but not nearest the spread is the mirror
    // (mb/06_14 at 64^3 turned its heading 90 degrees off over 40 frames).
    double near_cos = -1;
    double near_th = best_th;
    for (const double th : axes) {
      const double c = std::abs(std::cos(th - *spread));
      if (c > near_cos) {
        near_cos = c;
        near_th = th;
      }
    }
    if (near_th != best_th) return false;
  }
  if (max_turn > 0 && best_cos < std::cos(max_turn)) return false;
  if (second_cos >= 0 && mirror_margin > 0 &&
      std::acos(std::min(1.0, second_cos)) - std::acos(std::min(1.0, best_cos)) < mirror_margin) {
    return false;
  }
  *out = best_th;
  return true;
}

bool Tracker::width_heading(const Vec3& d, const Vec3& ref, const Vec3& spread, Vec3* l2r) {
  // The chest slab of the hull (head removed), all of it: the silhouettes
  // bound the hull's section across each camera's line of sight.
  // Frames in a row the spread's pick has held (set again below when it holds now).
  const int pending = std::exchange(cur_.width_pending_n, 0);
  const double h = body_.stature;
  const double top = options_.width_slab_top_ratio * h;
  const double bottom = options_.width_slab_bottom_ratio * h;
  slab_pts_.clear();
  Vec3 s = Vec3::Zero();
  for (std::size_t k = 0; k < pts_.size(); ++k) {
    if (active_[k] == 0) continue;
    const Vec3 p = pts_[k].cast<double>();
    const double along = (p - cur_.b).dot(d);
    if (along < top || along > bottom) continue;
    slab_pts_.push_back(pts_[k]);
    s += p;
  }
  if (static_cast<int>(slab_pts_.size()) < options_.min_component) return false;
  const Vec3 cog = s / static_cast<double>(slab_pts_.size());
  const Vec3 e1 = orthogonal_unit(Vec3::UnitX(), d, Vec3::UnitY());
  const Vec3 e2 = d.cross(e1);
  // Per camera: the direction across its line of sight, and the slab's
  // extent along it (the silhouette's width there).
  constexpr std::size_t kMax = 16;
  std::array<double, kMax> psi{}, lo{}, hi{};
  std::array<Vec3, kMax> across{};
  std::size_t m = 0;
  for (const Vec3& c : cameras_) {
    if (m == kMax) break;
    Vec3 v = c - cog;
    v -= v.dot(d) * d;
    if (v.norm() < 1e-6) continue;
    across[m] = d.cross(v).normalized();
    psi[m] = std::atan2(across[m].dot(e2), across[m].dot(e1));
    lo[m] = std::numeric_limits<double>::max();
    hi[m] = -std::numeric_limits<double>::max();
    ++m;
  }
  if (m < 2) return false;
  for (const Point3f& pf : slab_pts_) {
    const Vec3 q = pf.cast<double>() - cog;
    for (std::size_t i = 0; i < m; ++i) {
      const double x = q.dot(across[i]);
      lo[i] = std::min(lo[i], x);
      hi[i] = std::max(hi[i], x);
    }
  }
  const double edge = grid_.voxel_size().mean();
  std::array<double, kMax> w{};
  for (std::size_t i = 0; i < m; ++i) w[i] = hi[i] - lo[i] + edge;
  section_axes(std::span<const double>(psi.data(), m), std::span<const double>(w.data(), m),
               options_.torso_section_ratio, options_.width_near_best, axes_);
  // Of the candidates (two view directions leave a mirror pair), the one
  // whose axis is nearest the reference's, when the gates allow it.
  const Vec3 rf = unit_or(ref - ref.dot(d) * d, e1);
  const double ref_th = std::atan2(rf.dot(e2), rf.dot(e1));
  // The spread lies across d already (the torso covariance is taken there).
  std::optional<double> spread_th;
  if (options_.width_spread_check && spread.squaredNorm() > 0) {
    spread_th = std::atan2(spread.dot(e2), spread.dot(e1));
  }
  double best_th = 0;
  if (!pick_section_axis(axes_, ref_th, spread_th, options_.width_max_turn,
                         options_.width_mirror_margin, &best_th)) {
    // Refused: the spread's pick, if it holds for width_recover_frames.
    double th = 0;
    if (options_.width_recover_frames <= 0 || !spread_th ||
        !pick_by_spread(axes_, *spread_th, options_.width_mirror_margin, &th)) {
      return false;
    }
    const Vec3 line = std::cos(th) * e1 + std::sin(th) * e2;
    const bool same = pending > 0 && std::abs(line.dot(cur_.width_pending)) >=
                                         std::cos(options_.width_recover_step);
    cur_.width_pending_n = same ? pending + 1 : 1;
    cur_.width_pending = line;
    if (cur_.width_pending_n < options_.width_recover_frames) return false;
    best_th = th;
  }
  // Near a line of sight (or across one) the widths barely change with
  // theta: there the hull's own spread is the better estimate.
  for (std::size_t i = 0; i < m; ++i) {
    double a = std::fmod(std::abs(best_th - psi[i]), 3.14159265358979 / 2);
    a = std::min(a, 3.14159265358979 / 2 - a);
    if (a < options_.width_min_off) return false;
  }
  Vec3 u = std::cos(best_th) * e1 + std::sin(best_th) * e2;
  if (u.dot(rf) < 0) u = -u;
  *l2r = u;
  return true;
}

// ---------------------------------------------------------------- hands ---

bool Tracker::fit_hands(bool init, PoseResult& out) {
  hands_case_ = HandsCase::kNone;
  // The limb voxels (hull minus head and torso), for the elbow search.
  have_limb_occ_ = options_.use_hull && options_.elbow_candidates > 0;
  if (have_limb_occ_) {
    if (limb_occ_.spec() == grid_ && !limb_occ_.words().empty()) {
      limb_occ_.clear();
    } else {
      limb_occ_.reset(grid_);
    }
    for (std::size_t k = 0; k < ids_.size(); ++k) {
      if (active_[k] != 0) limb_occ_.set(ids_[k]);
    }
  }
  // V_hand: skin voxels outside the face within the reach sphere at B.
  const Point3f bf = cur_.b.cast<float>();
  const auto reach2 = static_cast<float>(body_.reach * body_.reach);
  tmp_ids_.clear();
  hand_skin_.clear();  // skin positions of the candidates
  const Point3f hcf = cur_.head_centre.cast<float>();
  const auto head2 = static_cast<float>(body_.head_radius * body_.head_radius);
  const auto clear2 =
      static_cast<float>(options_.hand_head_clearance * options_.hand_head_clearance) * head2;
  for (std::size_t c = 0; c < comps_.count(); ++c) {
    if (static_cast<int>(c) == face_comp_) continue;
    if (options_.hands_outside_head) {
      Point3f cs = Point3f::Zero();
      for (std::uint32_t m : comps_.component(c)) cs += skin_pts_[m];
      cs /= static_cast<float>(comps_.size(c));
      if ((cs - hcf).squaredNorm() < clear2) continue;
    }
    for (std::uint32_t m : comps_.component(c)) {
      if ((skin_pts_[m] - bf).squaredNorm() <= reach2) hand_skin_.push_back(m);
    }
  }
  std::sort(hand_skin_.begin(), hand_skin_.end());
  for (std::uint32_t m : hand_skin_) tmp_ids_.push_back(skin_ids_[m]);
  Components& hands = hand_comps_;
  labeler_.label(grid_, tmp_ids_, hands, min_skin_voxels_);
  if (init && !warm_init_ && hands.count() == 1 && options_.init_min_skin_component > 0 &&
      static_cast<std::size_t>(options_.init_min_skin_component) < min_skin_voxels_) {
    // A hand seen by fewer skin voxels than a hand should be (hanging at the
    // side, on a coarse grid) counts at initialisation when it lies across
    // D_l2r from the blob: all skin voxels within reach, outside the face
    // component and the head, relabelled down to init_min_skin_component.
    init_mark_.assign(skin_pts_.size(), 0);
    if (face_comp_ >= 0) {
      for (std::uint32_t m : comps_.component(static_cast<std::size_t>(face_comp_))) {
        init_mark_[m] = 1;
      }
    }
    init_skin_.clear();
    init_ids_.clear();
    for (std::size_t m = 0; m < skin_pts_.size(); ++m) {
      if (init_mark_[m] != 0 || (skin_pts_[m] - bf).squaredNorm() > reach2) continue;
      if (options_.hands_outside_head && (skin_pts_[m] - hcf).squaredNorm() < head2) continue;
      init_skin_.push_back(static_cast<std::uint32_t>(m));
      init_ids_.push_back(skin_ids_[m]);
    }
    labeler_.label(grid_, init_ids_, init_hands_,
                   static_cast<std::size_t>(options_.init_min_skin_component));
    // The blob seen before is the largest; the other hand is the component
    // across D_l2r from it that lies farthest out (stray skin voxels sit
    // nearer the midline: the crotch, a thigh's edge).
    auto lateral = [&](std::size_t c) {
      double sum = 0;
      for (std::uint32_t m : init_hands_.component(c)) {
        sum += (skin_pts_[init_skin_[m]].cast<double>() - cur_.b).dot(cur_.l2r);
      }
      return sum / static_cast<double>(init_hands_.size(c));
    };
    const double lat0 = init_hands_.count() > 0 ? lateral(0) : 0;
    std::size_t other = 0;
    double other_lat = 0;
    for (std::size_t c = 1; c < init_hands_.count(); ++c) {
      const double lat = lateral(c);
      if (lat * lat0 < 0 && std::abs(lat) > other_lat) {
        other = c;
        other_lat = std::abs(lat);
      }
    }
    if (other > 0) {
      // hands = the two components, positions into init_skin_.
      hands.members.assign(init_hands_.component(0).begin(), init_hands_.component(0).end());
      const auto o = init_hands_.component(other);
      hands.members.insert(hands.members.end(), o.begin(), o.end());
      hands.offsets = {0, static_cast<std::uint32_t>(init_hands_.size(0)),
                       static_cast<std::uint32_t>(hands.members.size())};
      std::swap(hand_skin_, init_skin_);
    }
  }
  auto hand_centre = [&](std::size_t c) {
    Vec3 s = Vec3::Zero();
    for (std::uint32_t m : hands.component(c)) s += skin_pts_[hand_skin_[m]].cast<double>();
    return Vec3(s / static_cast<double>(hands.size(c)));
  };
  auto hand_distance = [&](std::size_t c, const Vec3& p) {
    double best = std::numeric_limits<double>::max();
    for (std::uint32_t m : hands.component(c)) {
      best = std::min(best, (skin_pts_[hand_skin_[m]].cast<double>() - p).norm());
    }
    return best;
  };

  // How far (m) a hand lies beyond the reach of the shoulder of one side,
  // the shoulder taken at its anthropometric place on this frame's torso.
  const double reach = body_.arm + body_.hand_to_elbow;
  auto shoulder_at = [&](bool right) -> Vec3 {
    const double half = body_.shoulder_half_width;
    return cur_.b + cur_.t2d * body_.shoulder_drop + cur_.l2r * (right ? half : -half);
  };
  auto beyond_reach = [&](const Vec3& h, bool right) {
    return std::max(0.0, (h - shoulder_at(right)).norm() - options_.reach_slack * reach - 0.05);
  };
  Vec3& hl = J(cur_.j, Joint::kHandL);
  Vec3& hr = J(cur_.j, Joint::kHandR);
  Vec3& el = J(cur_.j, Joint::kElbowL);
  Vec3& er = J(cur_.j, Joint::kElbowR);
  const Vec3 phl = J(prev_.j, Joint::kHandL);
  const Vec3 phr = J(prev_.j, Joint::kHandR);
  const Vec3 pel = J(prev_.j, Joint::kElbowL);
  const Vec3 per = J(prev_.j, Joint::kElbowR);
  bool seen_l = false;
  bool seen_r = false;

  if (hands.count() >= 2) {
    const Vec3 h0 = hand_centre(0);
    const Vec3 h1 = hand_centre(1);
    std::vector<std::uint32_t>& f0 = set_a_;
    std::vector<std::uint32_t>& f1 = set_c_;
    forearm_set(h0, f0);
    forearm_set(h1, f1);
    const bool collide = intersects(f0, f1);
    const double apart = options_.init_collide_apart_ratio * body_.stature;
    const bool sides_clear =
        options_.init_collide_apart_ratio > 0 && std::abs((h0 - h1).dot(cur_.l2r)) >= apart;
    if (init && collide && !warm_init_ && !sides_clear) {
      out.reason = "forearms not distinct (initialisation needs two)";
      return false;
    }
    bool zero_right = false;
    if (init) {
      zero_right = (h0 - cur_.b).dot(cur_.l2r) > (h1 - cur_.b).dot(cur_.l2r);
    } else {
      // The previous hands moved on by hand_prediction of their last
      // motion (hands passing each other move 10 cm a frame); not from
      // joined hands (one blob, both hands at its centre), whose motion
      // from two hands is their meeting, nor from a carried hand.
      Vec3 qhl = phl;
      Vec3 qhr = phr;
      const Vec3 p2l = J(prev2_j_, Joint::kHandL);
      const Vec3 p2r = J(prev2_j_, Joint::kHandR);
      if (have_prev2_ && options_.hand_prediction > 0 && phl != phr && p2l != p2r &&
          prev_.carried[static_cast<std::size_t>(idx(Joint::kHandL))] == 0 &&
          prev_.carried[static_cast<std::size_t>(idx(Joint::kHandR))] == 0) {
        qhl += options_.hand_prediction * (phl - p2l);
        qhr += options_.hand_prediction * (phr - p2r);
      }
      const double keep = (h0 - qhr).norm() + (h1 - qhl).norm();
      const double swap = (h0 - qhl).norm() + (h1 - qhr).norm();
      zero_right = keep < swap;
      if (collide && std::abs(keep - swap) < options_.collide_continuity_margin) {
        // Section 4.3: sides from the constant forearm length, where the
        // previous hands do not already tell the sides apart.
        const double farm = body_.forearm;
        auto is_right = [&](const Vec3& h) {
          return std::abs((h - per).norm() - farm) < std::abs((h - pel).norm() - farm);
        };
        const bool r0 = is_right(h0);
        const bool r1 = is_right(h1);
        if (r0 != r1) zero_right = r0;
      }
      // A hand beyond the arm's reach of its shoulder is on the other side
      // (hands crossing, or the previous sides lost while the hands were
      // joined): the assignment that keeps both within reach wins.
      const double kept =
          beyond_reach(zero_right ? h0 : h1, true) + beyond_reach(zero_right ? h1 : h0, false);
      const double swapped =
          beyond_reach(zero_right ? h1 : h0, true) + beyond_reach(zero_right ? h0 : h1, false);
      if (swapped == 0 && kept > 0.1) zero_right = !zero_right;
      // Both hands far across the body's midline, each on the other's side:
      // swapped (cross_ratio; off by default, since straight arms crossed
      // before the chest put each hand 0.17 L across).
      if (options_.cross_ratio > 0) {
        const double across = options_.cross_ratio * body_.stature;
        const double lat_r = (zero_right ? h0 : h1).dot(cur_.l2r) - cur_.b.dot(cur_.l2r);
        const double lat_l = (zero_right ? h1 : h0).dot(cur_.l2r) - cur_.b.dot(cur_.l2r);
        if (lat_r < -across && lat_l > across) zero_right = !zero_right;
      }
    }
    hr = zero_right ? h0 : h1;
    hl = zero_right ? h1 : h0;
    if (!collide) {
      const Vec3 e0 = elbow_from(f0, h0);
      const Vec3 e1 = elbow_from(f1, h1);
      er = zero_right ? e0 : e1;
      el = zero_right ? e1 : e0;
      deactivate(f0);
      deactivate(f1);
      out.hands = HandsCase::kTwoDistinct;
    } else {
      // Point-to-line split of both forearms by the previous elbows; at a
      // (warm) initialisation, which has none, by the plane halfway
      // between the hands.
      set_union(f0, f1, set_b_);
      set_d_.clear();
      set_e_.clear();
      const Point3f hrf = hr.cast<float>();
      const Point3f hlf = hl.cast<float>();
      const Point3f erf = per.cast<float>();
      const Point3f elf = pel.cast<float>();
      const Point3f mid = 0.5F * (hrf + hlf);
      const Point3f across = hrf - hlf;
      for (std::uint32_t k : set_b_) {
        const bool right = init ? (pts_[k] - mid).dot(across) > 0
                                : distance_to_segment_sq(pts_[k], hrf, erf) <
                                      distance_to_segment_sq(pts_[k], hlf, elf);
        (right ? set_d_ : set_e_).push_back(k);
      }
      er = elbow_from(set_d_, hr);
      el = elbow_from(set_e_, hl);
      deactivate(set_b_);
      out.hands = HandsCase::kTwoColliding;
    }
    seen_l = seen_r = true;
  } else if (hands.count() == 1) {
    if (init && !warm_init_) {
      out.reason = "one hand blob (initialisation needs two distinct hands)";
      return false;
    }
    const Vec3 h = hand_centre(0);
    // A warm initialisation has no previous hands to tell a joined pair
    // from one hand seen: its one blob is taken as both hands, unless one
    // shoulder cannot reach it (init_one_hand_side): then it is the other
    // side's hand, and the hand not seen hangs from its shoulder, carried
    // as a hand lost from sight is (max_carry_frames).
    int init_side = 0;  // +1 the blob is the right hand, -1 the left, 0 both
    if (init && options_.init_one_hand_side) {
      const double off_r = beyond_reach(h, true);
      const double off_l = beyond_reach(h, false);
      if (off_r > 0 && off_l == 0) init_side = -1;
      if (off_l > 0 && off_r == 0) init_side = 1;
    }
    const bool joined =
        (init && init_side == 0) || (!init && hand_distance(0, phl) < options_.join_distance &&
                                     hand_distance(0, phr) < options_.join_distance);
    forearm_set(h, set_b_);
    if (init_side != 0) {
      const bool right = init_side > 0;
      (right ? hr : hl) = h;
      (right ? er : el) = elbow_from(set_b_, h);
      (right ? seen_r : seen_l) = true;
      const Vec3 s = shoulder_at(!right);
      (right ? el : er) = s + cur_.t2d * body_.arm;
      (right ? hl : hr) = s + cur_.t2d * (body_.arm + body_.hand_to_elbow);
      out.hands = HandsCase::kOne;
    } else if (joined) {
      hl = hr = h;
      // Split by the plane through the hands orthogonal to [E_r, E_l]
      // (to D_l2r at a warm initialisation).
      const Point3f n = (init ? cur_.l2r : unit_or(per - pel, cur_.l2r)).cast<float>();
      const Point3f hf = h.cast<float>();
      set_d_.clear();
      set_e_.clear();
      for (std::uint32_t k : set_b_) ((pts_[k] - hf).dot(n) > 0 ? set_d_ : set_e_).push_back(k);
      er = elbow_from(set_d_, h);
      el = elbow_from(set_e_, h);
      seen_l = seen_r = true;
      out.hands = HandsCase::kJoined;
    } else {
      bool right = hand_distance(0, phr) < hand_distance(0, phl);
      if (beyond_reach(h, !right) == 0 && beyond_reach(h, right) > 0.1) right = !right;
      (right ? hr : hl) = h;
      (right ? er : el) = elbow_from(set_b_, h);
      (right ? seen_r : seen_l) = true;
      out.hands = HandsCase::kOne;
    }
    deactivate(set_b_);
  } else {
    if (init) {
      out.reason = "no hands seen (initialisation needs two distinct hands)";
      return false;
    }
    out.hands = HandsCase::kNone;
  }
  if (options_.carry_hands_with_torso && !init && (!seen_l || !seen_r)) {
    // A hand not seen (in a pocket, behind the back, against the belly)
    // moves with the torso, not left where it was last seen: the rigid
    // motion of the torso frame (B; D_b2f, D_l2r, D_t2d) since the last frame.
    Eigen::Matrix3d before;
    Eigen::Matrix3d now;
    before << prev_.b2f, prev_.l2r, prev_.t2d;
    now << cur_.b2f, cur_.l2r, cur_.t2d;
    const Eigen::Matrix3d turn = now * before.transpose();
    const auto move = [&](Vec3& q) { q = cur_.b + turn * (q - prev_.b); };
    if (!seen_l) {
      move(hl);
      move(el);
    }
    if (!seen_r) {
      move(hr);
      move(er);
    }
  }
  for (Joint k : {Joint::kHandL, Joint::kElbowL}) carry(k, seen_l);
  for (Joint k : {Joint::kHandR, Joint::kElbowR}) carry(k, seen_r);
  hands_case_ = out.hands;
  return true;
}

void Tracker::carry(Joint k, bool seen) {
  int& c = cur_.carried[static_cast<std::size_t>(idx(k))];
  c = seen ? 0 : c + 1;
}

// ------------------------------------------------------------ shoulders ---

bool Tracker::limb_voxel(const Vec3& p) const {
  // GridSpec::locate's arithmetic, with the frame's voxel size kept: the arm
  // pairs' scoring makes some 10^5 of these per refine frame.
  const Vec3 f = (p - grid_.min).cwiseQuotient(voxel_size_);
  const int x = static_cast<int>(std::floor(f.x()));
  const int y = static_cast<int>(std::floor(f.y()));
  const int z = static_cast<int>(std::floor(f.z()));
  return grid_.inside(x, y, z) && limb_occ_.get(x, y, z);
}

int Tracker::arm_score(const Vec3& shoulder, const Vec3& elbow, const Vec3& hand) const {
  // Limb voxels the two segments run through (the shoulder end lies in the
  // torso, so the upper arm is sampled from its middle).
  constexpr int kSamples = 6;
  int s = 0;
  for (int i = 0; i < kSamples; ++i) {
    const double t = static_cast<double>(i) / kSamples;
    s += limb_voxel(elbow + (hand - elbow) * (0.8 * t)) ? 1 : 0;
    s += limb_voxel(elbow + (shoulder - elbow) * (0.6 * t)) ? 1 : 0;
  }
  return s;
}

Eigen::Vector3d Tracker::elbow_on_circle(const Vec3& shoulder, const Vec3& hand, const Vec3& guess,
                                         const Vec3& lateral, int* score_out, double upper,
                                         double lower) const {
  // The elbow lies on the circle where the sphere of radius L_arm about the
  // shoulder meets the sphere of the forearm length about the hand.
  const double la = upper > 0 ? upper : body_.arm;
  const double lf = lower > 0 ? lower : body_.hand_to_elbow;
  const double d = (hand - shoulder).norm();
  const Vec3 u = unit_or(hand - shoulder, -Vec3::UnitZ());
  if (d >= la + lf || d <= std::abs(la - lf)) {
    const Vec3 e = shoulder + u * (d >= la + lf ? la : la * d / std::max(la + lf, 1e-9));
    // A hand out of the arm's reach (beyond 10 % slack for the lengths'
    // error) cannot hang from this shoulder: no score.
    if (score_out != nullptr) {
      *score_out = have_limb_occ_ && d <= 1.1 * (la + lf) ? arm_score(shoulder, e, hand) : 0;
    }
    return e;
  }
  const double a = (d * d + la * la - lf * lf) / (2 * d);
  const double r = std::sqrt(std::max(0.0, la * la - a * a));
  const Vec3 centre = shoulder + u * a;
  const Vec3 e1 = orthogonal_unit(guess - centre, u, orthogonal_unit(cur_.b2f, u, Vec3::UnitX()));
  const Vec3 nearest = centre + e1 * r;
  const int n = options_.elbow_candidates;
  if (score_out != nullptr) *score_out = 0;
  if (!have_limb_occ_ || n <= 0) return nearest;
  // Score each candidate by the limb voxels its two segments run through
  // (the shoulder end lies in the torso, so the upper arm is sampled from
  // its middle); keep the best, near-ties to the one nearest the guess.
  const Vec3 e2 = u.cross(e1);
  const Vec3 outward = unit_or(lateral - cur_.b2f, lateral);
  int best_score = -1;
  std::array<double, 360> score{};
  double best_value = -std::numeric_limits<double>::max();
  for (int k = 0; k < n; ++k) {
    const double th = 2 * 3.14159265358979 * k / n;
    const Vec3 e = centre + r * (std::cos(th) * e1 + std::sin(th) * e2);
    const int s = arm_score(shoulder, e, hand);
    best_score = std::max(best_score, s);
    // The hull's evidence, less the distance from the forearm's own elbow
    // (elbow_guess_weight samples per circle radius), plus the anatomical
    // side (elbow_outward_score per radius out and back of the circle's
    // centre: a hull bulge in front of an arm hanging against the torso
    // scores the forward candidates as high).
    const double v = s - options_.elbow_guess_weight * (e - guess).norm() / r +
                     options_.elbow_outward_score * (e - centre).dot(outward) / r;
    score[static_cast<std::size_t>(k)] = v;
    best_value = std::max(best_value, v);
  }
  if (score_out != nullptr) *score_out = best_score;
  Vec3 best = nearest;
  double best_d = std::numeric_limits<double>::max();
  for (int k = 0; k < n; ++k) {
    if (score[static_cast<std::size_t>(k)] < best_value - 1) continue;
    const double th = 2 * 3.14159265358979 * k / n;
    const Vec3 e = centre + r * (std::cos(th) * e1 + std::sin(th) * e2);
    // Near-ties: nearest the guess, and anatomically an elbow points away
    // from the body's front and midline when the arm is bent (outwards and
    // backwards), which the limb voxels cannot tell when the arm touches
    // the torso.
    const double dd =
        (e - guess).norm() / r - options_.elbow_outward_weight * (e - centre).dot(outward) / r;
    if (dd < best_d) {
      best_d = dd;
      best = e;
    }
  }
  return best;
}

Eigen::Vector3d Tracker::elbow_on_shifted_circles(const Vec3& shoulder, const Vec3& hand,
                                                  const Vec3& guess, const Vec3& lateral,
                                                  const Vec3& at_prior, int base) const {
  Vec3 best = at_prior;
  const double shift = options_.elbow_shoulder_shift_ratio * body_.stature;
  if (shift <= 0) return best;
  int best_score = base;
  for (const double sign : {1.0, -1.0}) {
    int score = 0;
    const Vec3 e =
        elbow_on_circle(shoulder + cur_.b2f * (sign * shift), hand, guess, lateral, &score);
    if (score >= base + options_.elbow_shoulder_margin && score > best_score) {
      best_score = score;
      best = e;
    }
  }
  return best;
}

void Tracker::fit_shoulders() {
  gather_sphere(cur_.b, body_.reach, set_a_);
  tmp_ids_.clear();
  for (std::uint32_t k : set_a_) tmp_ids_.push_back(ids_[k]);
  labeler_.label(grid_, tmp_ids_, comps_, static_cast<std::size_t>(options_.min_component));
  tmp_pts_.clear();
  for (std::uint32_t k : set_a_) tmp_pts_.push_back(pts_[k]);
  const double drop = body_.shoulder_drop;
  const double half = body_.shoulder_half_width;
  // The shoulders lie at the middle of the chest's depth at their height,
  // which need not be B's (a head carried forward of the chest): the
  // shoulders' targets move by `ahead` (shoulder_depth_centre).
  Vec3 ahead = Vec3::Zero();
  if (options_.shoulder_depth_centre) {
    const double h = body_.stature;
    const double slab = std::max(0.015 * h, grid_.voxel_size().z());
    const double depth = 0.12 * h;
    tmp_widths_.clear();
    for (const Point3f& pf : pts_) {
      const Vec3 q = pf.cast<double>() - cur_.b;
      const double f = q.dot(cur_.b2f);
      if (std::abs(q.dot(cur_.t2d) - drop) > slab || std::abs(f) > depth ||
          std::abs(q.dot(cur_.l2r)) > 0.5 * half) {
        continue;
      }
      tmp_widths_.push_back(f);
    }
    if (static_cast<int>(tmp_widths_.size()) >= options_.min_component) {
      const auto q = tmp_widths_.begin() + static_cast<std::ptrdiff_t>(tmp_widths_.size() / 2);
      std::nth_element(tmp_widths_.begin(), q, tmp_widths_.end());
      ahead = cur_.b2f * *q;
    }
  }
  used_.assign(comps_.count(), 0);
  // The elbows on their circles, when the side check below has found them.
  std::array<Vec3, 2> circle_elbow{Vec3::Zero(), Vec3::Zero()};
  bool have_circle_elbows = false;
  if (options_.elbow_ik && have_limb_occ_ && options_.arm_swap_margin > 0 &&
      (hands_case_ == HandsCase::kTwoDistinct || hands_case_ == HandsCase::kTwoColliding)) {
    // Which hand hangs from which shoulder, by the hull: the limb voxels
    // along the best elbow circle of each assignment. A swap wins only by a
    // clear margin (arms against the torso score alike either way).
    const Vec3 pl = cur_.b + cur_.t2d * drop - cur_.l2r * half;
    const Vec3 pr = cur_.b + cur_.t2d * drop + cur_.l2r * half;
    Vec3& hl = J(cur_.j, Joint::kHandL);
    Vec3& hr = J(cur_.j, Joint::kHandR);
    const Vec3& el = J(cur_.j, Joint::kElbowL);
    const Vec3& er = J(cur_.j, Joint::kElbowR);
    int kl = 0, kr = 0, sl = 0, sr = 0;
    const Vec3 ekl = elbow_on_circle(pl, hl, el, -cur_.l2r, &kl);
    const Vec3 ekr = elbow_on_circle(pr, hr, er, cur_.l2r, &kr);
    const Vec3 esl = elbow_on_circle(pl, hr, er, -cur_.l2r, &sl);
    const Vec3 esr = elbow_on_circle(pr, hl, el, cur_.l2r, &sr);
    arm_swapped_ = sl + sr >= kl + kr + options_.arm_swap_margin;
    if (arm_swapped_) {
      std::swap(hl, hr);
      std::swap(J(cur_.j, Joint::kElbowL), J(cur_.j, Joint::kElbowR));
    }
    // The chosen assignment's elbows (the hands and guesses, references, now
    // on their sides), on the prior's circles or on moved ones.
    circle_elbow = {elbow_on_shifted_circles(pl, hl, el, -cur_.l2r, arm_swapped_ ? esl : ekl,
                                             arm_swapped_ ? sl : kl),
                    elbow_on_shifted_circles(pr, hr, er, cur_.l2r, arm_swapped_ ? esr : ekr,
                                             arm_swapped_ ? sr : kr)};
    have_circle_elbows = true;
  }
  if (options_.measure_arms && options_.elbow_ik && have_limb_occ_ && measuring_ &&
      (hands_case_ == HandsCase::kTwoDistinct ||
       (options_.measure_arms_colliding && hands_case_ == HandsCase::kTwoColliding))) {
    // Score each candidate pair of arm lengths on this frame's arms.
    const double h = body_.stature;
    for (int side = 0; side < 2; ++side) {
      const bool right = side == 1;
      const Vec3 centre = cur_.b + cur_.t2d * drop;
      const Vec3& hand = J(cur_.j, right ? Joint::kHandR : Joint::kHandL);
      const Vec3& guess = J(cur_.j, right ? Joint::kElbowR : Joint::kElbowL);
      for (std::size_t w = 0; w < kArmWidths.size(); ++w) {
        const Vec3 at = centre + cur_.l2r * ((right ? 1 : -1) * kArmWidths[w] * h);
        for (std::size_t i = 0; i < arm_totals_[w].size(); ++i) {
          int sc = 0;
          elbow_on_circle(at, hand, guess, right ? cur_.l2r : Vec3(-cur_.l2r), &sc,
                          kArmUpper[i / kArmLower.size()] * h, kArmLower[i % kArmLower.size()] * h);
          arm_totals_[w][i] += sc;
        }
      }
    }
    ++arm_frames_;
  }
  for (int side = 0; side < 2; ++side) {
    const bool right = side == 1;
    Vec3 e = J(cur_.j, right ? Joint::kElbowR : Joint::kElbowL);
    // Where the shoulder sits on the torso frame (anthropometric prior).
    const Vec3 prior = cur_.b + cur_.t2d * drop + cur_.l2r * (right ? half : -half);
    if (options_.elbow_ik) {
      // The elbow on the circle of the two arm lengths about the shoulder
      // prior and the hand, where the hull has the arm.
      const Vec3 h = J(cur_.j, right ? Joint::kHandR : Joint::kHandL);
      e = have_circle_elbows ? circle_elbow[static_cast<std::size_t>(side)]
                             : elbow_on_circle(prior, h, e, right ? cur_.l2r : Vec3(-cur_.l2r));
      J(cur_.j, right ? Joint::kElbowR : Joint::kElbowL) = e;
    }
    Vec3 target = prior;
    const int c = nearest_component(comps_, tmp_pts_, e);
    if (c >= 0) {
      Vec3 s = Vec3::Zero();
      for (std::uint32_t m : comps_.component(static_cast<std::size_t>(c))) {
        s += tmp_pts_[m].cast<double>();
      }
      const Vec3 cog = s / static_cast<double>(comps_.size(static_cast<std::size_t>(c)));
      const Vec3 paper = e + unit_or(cog - e, prior - e) * body_.arm;
      const double w = options_.shoulder_prior_weight;
      target = (1 - w) * paper + w * prior;
      used_[static_cast<std::size_t>(c)] = 1;
    }
    target += ahead;
    J(cur_.j, right ? Joint::kShoulderR : Joint::kShoulderL) =
        e + unit_or(target - e, Vec3::UnitZ()) * body_.arm;
  }
  for (std::size_t c = 0; c < comps_.count(); ++c) {
    if (used_[c] == 0) continue;
    for (std::uint32_t m : comps_.component(c)) active_[set_a_[m]] = 0;
  }
}

// ----------------------------------------------------------------- legs ---

bool Tracker::fit_legs(bool init, PoseResult& out) {
  const Vec3 up = -cur_.t2d;
  labelled_cut_ = -1;
  if (init) {
    // Section 5: two foot components below L_stat / 8 give coarse legs.
    const double zmax = grid_.min.z() + options_.feet_height_ratio * body_.stature;
    set_a_.clear();
    tmp_ids_.clear();
    for (std::size_t k = 0; k < pts_.size(); ++k) {
      if (active_[k] != 0 && pts_[k].z() < zmax) {
        set_a_.push_back(static_cast<std::uint32_t>(k));
        tmp_ids_.push_back(ids_[k]);
      }
    }
    labeler_.label(grid_, tmp_ids_, comps_, static_cast<std::size_t>(options_.min_component));
    const Vec3 p = cur_.p;
    Vec3 foot[2];
    // Feet side by side touching: one component, as wide across D_l2r as
    // two feet, split at the pelvis's sagittal plane (joined_feet_width_ratio).
    bool joined = false;
    if (comps_.count() == 1 && options_.joined_feet_width_ratio > 0) {
      double lo = std::numeric_limits<double>::max();
      double hi = -lo;
      Vec3 sum[2] = {Vec3::Zero(), Vec3::Zero()};
      int n[2] = {0, 0};
      for (std::uint32_t m : comps_.component(0)) {
        const Vec3 q = pts_[set_a_[m]].cast<double>();
        const double lat = (q - p).dot(cur_.l2r);
        lo = std::min(lo, lat);
        hi = std::max(hi, lat);
        const int half = lat > 0 ? 1 : 0;
        sum[half] += q;
        ++n[half];
      }
      const int min_c = options_.min_component;
      joined = hi - lo >= options_.joined_feet_width_ratio * body_.stature && n[0] >= min_c &&
               n[1] >= min_c;
      if (joined) {
        foot[0] = sum[1] / static_cast<double>(n[1]);  // the right half
        foot[1] = sum[0] / static_cast<double>(n[0]);
      }
    }
    // A known body with a foot off the floor: the feet from the legs.
    Vec3 knee[2];
    bool folded[2] = {false, false};
    const bool from_legs = comps_.count() < 2 && !joined && warm_init_ &&
                           options_.warm_init_leg_components && body_.crotch_drop > 0 &&
                           feet_from_leg_components(foot, knee, folded);
    if (!from_legs) folded[0] = folded[1] = false;
    if (comps_.count() < 2 && !joined && !from_legs) {
      out.reason = "feet joined (initialisation needs two foot components)";
      return false;
    }
    joined = joined || from_legs;  // foot[0] is the right one in both
    for (int c = 0; c < 2 && !joined; ++c) {
      Vec3 s = Vec3::Zero();
      for (std::uint32_t m : comps_.component(static_cast<std::size_t>(c))) {
        s += pts_[set_a_[m]].cast<double>();
      }
      foot[c] = s / static_cast<double>(comps_.size(static_cast<std::size_t>(c)));
    }
    bool zero_right = joined || (foot[0] - p).dot(cur_.l2r) > (foot[1] - p).dot(cur_.l2r);
    // The feet's sides from their own offsets are a guess in a stride (one
    // foot ahead of the other, both near the midline). The thighs just
    // below the crotch lie either side of it whatever the stride: when the
    // legs below the crotch are two components, each foot takes the side
    // of the thigh it hangs from.
    int side_of_foot[2] = {0, 0};  // +1 right, -1 left, 0 unknown
    if (const double cu = joined ? 0 : crotch_extent(); cu > 0) {
      const Components& legs = label_below(cu);
      for (std::size_t c = 0; c < legs.count(); ++c) {
        const auto comp = legs.component(c);
        double lat = 0;
        if (!upper_thigh_lateral(comp, cu, lat)) continue;
        bool has_foot[2] = {false, false};
        // Which foot components it holds (a foot voxel is a leg voxel too).
        for (int f = 0; f < 2; ++f) {
          const auto fm = comps_.component(static_cast<std::size_t>(f));
          const std::uint32_t probe = set_a_[fm[fm.size() / 2]];
          has_foot[f] = std::any_of(comp.begin(), comp.end(),
                                    [&](std::uint32_t m) { return set_c_[m] == probe; });
        }
        if (has_foot[0] == has_foot[1]) continue;  // both feet or none: no side from it
        side_of_foot[has_foot[0] ? 0 : 1] = lat > 0 ? 1 : -1;
      }
    }
    if (side_of_foot[0] != 0 && side_of_foot[1] == -side_of_foot[0]) {
      zero_right = side_of_foot[0] > 0;
    }
    for (int side = 0; side < 2; ++side) {
      const bool right = side == 1;
      const int slot = (right == zero_right) ? 0 : 1;
      const Vec3 v = foot[slot] - p;
      const double n = std::max(v.norm(), 1e-6);
      J(prev_.j, right ? Joint::kHipR : Joint::kHipL) = p;
      J(prev_.j, right ? Joint::kKneeR : Joint::kKneeL) =
          folded[slot] ? knee[slot] : p + v * body_.thigh / n;
      J(prev_.j, right ? Joint::kFootR : Joint::kFootL) =
          folded[slot] ? foot[slot] : p + v * (body_.thigh + body_.calf) / n;
    }
  }
  // Section 4.5: point-to-line mapping onto the previous leg segments,
  // moved on by leg_prediction of their last motion.
  const auto ahead = [&](Joint k) -> Point3f {
    Vec3 q = J(prev_.j, k);
    if (!init && have_prev2_ && options_.leg_prediction > 0 &&
        prev_.carried[static_cast<std::size_t>(idx(k))] == 0) {
      q += options_.leg_prediction * (q - J(prev2_j_, k));
    }
    return q.cast<float>();
  };
  const Point3f seg[4][2] = {{ahead(Joint::kHipL), ahead(Joint::kKneeL)},
                             {ahead(Joint::kKneeL), ahead(Joint::kFootL)},
                             {ahead(Joint::kHipR), ahead(Joint::kKneeR)},
                             {ahead(Joint::kKneeR), ahead(Joint::kFootR)}};
  const int nseg = 4;
  const auto max2 = static_cast<float>(options_.leg_max_distance * options_.leg_max_distance);
  const auto stray2 =
      std::min(max2, static_cast<float>(options_.leg_stray_radius * options_.leg_stray_radius));
  const Point3f pf = cur_.p.cast<float>();
  const Point3f upf = up.cast<float>();
  for (auto& s : leg_sets_) s.clear();
  // Below the crotch the legs are apart unless they touch: when the voxels
  // there are two large components, one on either side of the body, each
  // is all one leg's (a leg swinging past the other in a stride comes near
  // the other's segments, and point-to-line mapping would split it).
  leg_side_.assign(pts_.size(), -1);
  if (!init && body_.crotch_drop > 0) out.legs_split = split_legs_below_crotch(seg);
  if (init) cur_.planted = {false, false};
  if (!init && !out.legs_split && options_.foot_plant_frames > 0) {
    out.feet_planted = split_feet_at_plants(&out.feet_footprint);
  }
  for (std::size_t k = 0; k < pts_.size(); ++k) {
    if (active_[k] == 0) continue;
    // Remains of the torso above the pelvis cap are not legs.
    if ((pts_[k] - pf).dot(upf) > 0.05F) continue;
    if (leg_side_[k] == 0 || leg_side_[k] == 1) {
      const int s0 = 2 * leg_side_[k];
      const int s = distance_to_segment_sq(pts_[k], seg[s0][0], seg[s0][1]) <=
                            distance_to_segment_sq(pts_[k], seg[s0 + 1][0], seg[s0 + 1][1])
                        ? s0
                        : s0 + 1;
      leg_sets_[static_cast<std::size_t>(s)].push_back(static_cast<std::uint32_t>(k));
      continue;
    }
    int best = -1;
    float best_d = leg_side_[k] == kStrayBelowCrotch ? stray2 : max2;
    for (int s = 0; s < nseg; ++s) {
      const float d = distance_to_segment_sq(pts_[k], seg[s][0], seg[s][1]);
      if (d < best_d) {
        best_d = d;
        best = s;
      }
    }
    if (best >= 0)
      leg_sets_[static_cast<std::size_t>(best)].push_back(static_cast<std::uint32_t>(k));
  }
  const auto min_c = static_cast<std::size_t>(options_.min_component);
  bool any = false;
  for (int side = 0; side < 2; ++side) {
    const bool right = side == 1;
    const auto& thigh = leg_sets_[static_cast<std::size_t>(2 * side)];
    const auto& calf = leg_sets_[static_cast<std::size_t>(2 * side + 1)];
    const Joint hip_j = right ? Joint::kHipR : Joint::kHipL;
    const Joint knee_j = right ? Joint::kKneeR : Joint::kKneeL;
    const Joint foot_j = right ? Joint::kFootR : Joint::kFootL;
    if (calf.size() < min_c) {
      for (Joint k : {hip_j, knee_j, foot_j}) carry(k, false);
      continue;
    }
    any = true;
    // The calf set holds the foot too. Its sole (the farthest voxels along
    // the calf axis) anchors the ankle at ankle_height above it; the axis
    // itself comes from the calf without the foot (see README).
    const Vec3 thigh_c = thigh.size() >= min_c ? centroid_of(thigh) : J(prev_.j, hip_j);
    const Inertia ic0 = inertia_of(calf);
    Vec3 axis = ic0.principal();
    if (axis.dot(ic0.centroid - thigh_c) < 0) axis = -axis;  // towards the foot
    float t_max = -std::numeric_limits<float>::max();
    const Point3f c0 = ic0.centroid.cast<float>();
    const Point3f a0 = axis.cast<float>();
    for (std::uint32_t k : calf) t_max = std::max(t_max, (pts_[k] - c0).dot(a0));
    const auto clear = static_cast<float>(options_.foot_clear_ratio * body_.stature);
    set_e_.clear();
    for (std::uint32_t k : calf) {
      if ((pts_[k] - c0).dot(a0) < t_max - clear) set_e_.push_back(k);
    }
    const Inertia ic = set_e_.size() >= min_c ? inertia_of(set_e_) : ic0;
    Vec3 shank = ic.principal();
    if (shank.dot(axis) < 0) shank = -shank;
    float s_max = -std::numeric_limits<float>::max();
    const Point3f c1 = ic.centroid.cast<float>();
    const Point3f a1 = shank.cast<float>();
    for (std::uint32_t k : calf) s_max = std::max(s_max, (pts_[k] - c1).dot(a1));
    double ankle_up = options_.ankle_height_ratio * body_.stature;
    // The pass below is needed to measure a standing foot's reach, or to
    // test a foot on a tilted shank once that reach is known.
    const double r0 = body_.foot_reach;
    const bool upright = std::abs(shank.z()) > 0.9;
    const bool tilted = std::abs(shank.z()) < std::cos(options_.pointed_foot_min_tilt);
    if (options_.pointed_foot_fraction > 0 && ((measuring_ && upright) || (r0 > 0 && tilted))) {
      // The foot's reach from the shank's axis near the far end: a flat
      // foot's toes stand out by about the foot's length, a pointed foot's
      // by its thickness.
      const auto from = s_max - static_cast<float>(options_.foot_window_ratio * body_.stature);
      float off2 = 0;
      float s_min = s_max;
      float t_off = s_max;  // the farthest voxel from the axis, along it
      for (std::uint32_t k : calf) {
        const Point3f d = pts_[k] - c1;
        const float t = d.dot(a1);
        s_min = std::min(s_min, t);
        if (t <= from) continue;
        const float o2 = (d - a1 * t).squaredNorm();
        if (o2 > off2) {
          off2 = o2;
          t_off = t;
        }
      }
      const double off = std::sqrt(static_cast<double>(off2));
      if (measuring_ && upright) foot_reaches_.push_back(off);
      // Only a whole lower leg (knee to toes) says the foot points (a leg
      // in the air is often cut short of its foot), only with the toes (the
      // voxel farthest from the axis) at the far end (a foot bent back
      // towards the shin also reaches little from the axis), and only on a
      // tilted shank (a walker's flat foot under a near-upright shank
      // reaches as little when the legs are close).
      if (r0 > 0 && off < options_.pointed_foot_fraction * r0 && s_max - s_min > body_.calf &&
          s_max - t_off < options_.pointed_toe_end_ratio * body_.stature && tilted) {
        ankle_up = std::max(ankle_up, std::sqrt(r0 * r0 - off * off));
      }
    }
    const Vec3 foot = ic.centroid + shank * (static_cast<double>(s_max) - ankle_up);
    const Vec3 knee = foot - shank * body_.calf;
    Vec3 hip_far = J(prev_.j, hip_j);
    if (thigh.size() >= min_c) {
      const Inertia it = inertia_of(thigh);
      auto [t0, t1] = it.extrema();
      hip_far = (t0 - ic.centroid).norm() > (t1 - ic.centroid).norm() ? t0 : t1;
    }
    J(cur_.j, foot_j) = foot;
    J(cur_.j, knee_j) = knee;
    // The thigh set's far extremum is pulled by torso voxels outside the
    // cylinder (hips wider than R_torso); the pelvis frame gives a steadier
    // hip target, blended in by hip_prior_weight (see README).
    const Vec3 prior = hip_prior(right);
    if (measuring_) {
      const double out_sign = right ? 1 : -1;
      const Vec3 q = knee - cur_.b;
      knees_local_.emplace_back(q.dot(cur_.t2d), out_sign * q.dot(cur_.l2r), q.dot(cur_.b2f));
      const Vec3 f = foot - cur_.b;
      feet_local_.emplace_back(f.dot(cur_.t2d), out_sign * f.dot(cur_.l2r), f.dot(cur_.b2f));
    }
    if (measuring_ && options_.measure_hip_forward && body_.crotch_drop > 0) {
      // How far the hips lie ahead of the torso's axis, which the axis does
      // not tell (a skeleton's hip joints may lie ahead of its spine): on
      // the line from the knee through the thigh's top below the crotch
      // (clear of the torso's voxels), at the thigh's length. Upright
      // thighs only: a swinging leg's knee is the least certain, and its
      // line tilts with the stride.
      const double h = body_.stature;
      const auto d0 = static_cast<float>(body_.crotch_drop + options_.hip_forward_gap_ratio * h);
      const auto d1 = static_cast<float>(d0 + options_.hip_forward_slab_ratio * h);
      const Point3f bf = cur_.b.cast<float>();
      const Point3f df = cur_.t2d.cast<float>();
      Vec3 sum = Vec3::Zero();
      std::size_t n = 0;
      for (std::uint32_t k : thigh) {
        const float d = (pts_[k] - bf).dot(df);
        if (d < d0 || d > d1) continue;
        sum += pts_[k].cast<double>();
        ++n;
      }
      const Vec3 along = unit_or(sum / std::max<double>(1.0, static_cast<double>(n)) - knee, up);
      if (n >= min_c && along.dot(up) > std::cos(options_.hip_forward_max_tilt)) {
        const Vec3 on_line = knee + along * body_.thigh;
        hip_forwards_.push_back((on_line - prior).dot(cur_.b2f) + body_.hip_forward);
      }
    }
    const double w = options_.hip_prior_weight;
    const Vec3 target = (1 - w) * hip_far + w * prior;
    J(cur_.j, hip_j) = knee + unit_or(target - knee, up) * body_.thigh;
    for (Joint k : {hip_j, knee_j, foot_j}) carry(k, true);
  }
  if (init && !any) {
    out.reason = "legs not found";
    return false;
  }
  if (!init && options_.folded_leg_fit && options_.warm_init_folded_fit > 0 &&
      body_.crotch_drop > 0) {
    out.legs_folded = refit_folded_legs();
    if (out.legs_folded == 0 && options_.folded_leg_hip_shift > 0) {
      out.legs_folded = refit_displaced_leg() ? 1 : 0;
    }
  }
  if (!init && options_.foot_plant_frames > 0) update_plants();
  return true;
}

bool Tracker::split_feet_at_plants(bool* by_footprint) {
  *by_footprint = false;
  if (!cur_.planted[0] && !cur_.planted[1]) return false;
  const auto zmax = static_cast<float>(grid_.min.z() + options_.feet_height_ratio * body_.stature);
  labelled_cut_ = -1;  // set_c_ and hand_comps_ are the feet's now
  set_c_.clear();
  tmp_ids_.clear();
  for (std::size_t k = 0; k < pts_.size(); ++k) {
    if (active_[k] != 0 && pts_[k].z() < zmax && leg_side_[k] < 0) {
      set_c_.push_back(static_cast<std::uint32_t>(k));
      tmp_ids_.push_back(ids_[k]);
    }
  }
  // hand_comps_ is free: the hands are done with it this frame.
  Components& feet = hand_comps_;
  labeler_.label(grid_, tmp_ids_, feet, static_cast<std::size_t>(options_.min_component));
  const auto r2 = static_cast<float>(options_.foot_plant_radius * options_.foot_plant_radius);
  // Whether component c holds a voxel within foot_plant_radius of q across the floor.
  const auto reaches = [&](std::size_t c, const Vec3& q) {
    const Point3f qf = q.cast<float>();
    const auto comp = feet.component(c);
    return std::any_of(comp.begin(), comp.end(), [&](std::uint32_t m) {
      const Point3f d = pts_[set_c_[m]] - qf;
      return d.x() * d.x() + d.y() * d.y() <= r2;
    });
  };
  // The component holding voxels about each planted ankle; -1 none, -2
  // more than one.
  int at[2] = {-1, -1};
  for (int side = 0; side < 2; ++side) {
    if (!cur_.planted[static_cast<std::size_t>(side)]) continue;
    for (std::size_t c = 0; c < feet.count(); ++c) {
      if (!reaches(c, cur_.plant[static_cast<std::size_t>(side)])) continue;
      at[side] = at[side] == -1 ? static_cast<int>(c) : -2;
    }
    // No hull about it: the foot lifted.
    if (at[side] == -1) cur_.planted[static_cast<std::size_t>(side)] = false;
  }
  if (at[0] == -2 || at[1] == -2 || (at[0] >= 0 && at[0] == at[1])) return false;
  if (at[0] < 0 && at[1] < 0) return false;
  const auto cols = static_cast<std::uint32_t>(grid_.nx) * static_cast<std::uint32_t>(grid_.ny);
  // A planted foot's component that also reaches the other ankle's last
  // place, or has grown by half since the plant was first held, holds both
  // feet (touching, or merged at a coarse grid): split by the plant's
  // footprint when only that foot is planted, else no say.
  for (int side = 0; side < 2; ++side) {
    if (at[side] < 0) continue;
    const auto s = static_cast<std::size_t>(side);
    const auto c = static_cast<std::size_t>(at[side]);
    int& n = cur_.plant_size[s];
    auto& cells = cur_.plant_cells[s];
    const Vec3& other_ankle = J(prev_.j, side == 1 ? Joint::kFootL : Joint::kFootR);
    const bool both =
        reaches(c, other_ankle) || (n > 0 && 2 * feet.size(c) > 3 * static_cast<std::size_t>(n));
    if (both) {
      // Not when the other ankle was above the floor slab (a foot raised
      // over the stance foot is not in its component).
      if (!options_.foot_plant_footprint || cells.empty() || cur_.planted[1 - s] ||
          other_ankle.z() >= zmax) {
        return false;
      }
      const auto comp = feet.component(c);
      const auto outside = [&](std::uint32_t m) {
        return !std::binary_search(cells.begin(), cells.end(), ids_[set_c_[m]] % cols);
      };
      const auto rest = std::count_if(comp.begin(), comp.end(), outside);
      if (static_cast<double>(rest) >= options_.foot_plant_footprint_rest * n) {
        for (std::uint32_t m : comp) {
          leg_side_[set_c_[m]] = static_cast<std::int8_t>(outside(m) ? 1 - side : side);
        }
        *by_footprint = true;
        return true;
      }
      // Too little outside the footprint for a foot: the other foot is
      // another component as large (this one all the planted foot's) or
      // hidden in the footprint (none: no say).
      bool other = false;
      for (std::size_t o = 0; o < feet.count() && !other; ++o) {
        other =
            o != c && static_cast<double>(feet.size(o)) >= options_.foot_plant_footprint_rest * n;
      }
      if (!other) return false;
    }
    if (n == 0) {
      // The footprint: the component's floor columns and those next to
      // them across the floor, kept while the plant is held.
      n = static_cast<int>(feet.size(c));
      cells.clear();
      const auto nx = static_cast<std::uint32_t>(grid_.nx);
      const auto ny = static_cast<std::uint32_t>(grid_.ny);
      for (std::uint32_t m : feet.component(c)) {
        const std::uint32_t col = ids_[set_c_[m]] % cols;
        const std::uint32_t x = col % nx;
        const std::uint32_t y = col / nx;
        for (std::uint32_t yy = y > 0 ? y - 1 : 0; yy <= std::min(y + 1, ny - 1); ++yy) {
          for (std::uint32_t xx = x > 0 ? x - 1 : 0; xx <= std::min(x + 1, nx - 1); ++xx) {
            cells.push_back(xx + nx * yy);
          }
        }
      }
      std::sort(cells.begin(), cells.end());
      cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
    }
  }
  // A planted foot's component is its own; the largest other one is the
  // other foot's when that foot is not planted elsewhere.
  int comp_of[2] = {at[0], at[1]};
  for (int side = 0; side < 2; ++side) {
    const int other = 1 - side;
    if (comp_of[side] >= 0 || cur_.planted[static_cast<std::size_t>(side)]) continue;
    std::size_t best_size = 0;
    for (std::size_t c = 0; c < feet.count(); ++c) {
      if (static_cast<int>(c) == comp_of[other] || feet.size(c) <= best_size) continue;
      best_size = feet.size(c);
      comp_of[side] = static_cast<int>(c);
    }
  }
  for (int side = 0; side < 2; ++side) {
    if (comp_of[side] < 0) continue;
    for (std::uint32_t m : feet.component(static_cast<std::size_t>(comp_of[side]))) {
      leg_side_[set_c_[m]] = static_cast<std::int8_t>(side);
    }
  }
  return true;
}

void Tracker::update_plants() {
  const double step = options_.foot_still_step;
  const double r = options_.foot_plant_radius;
  auto across = [](const Vec3& a, const Vec3& b) { return (a - b).head<2>().norm(); };
  for (int side = 0; side < 2; ++side) {
    const auto s = static_cast<std::size_t>(side);
    const Joint foot_j = side == 1 ? Joint::kFootR : Joint::kFootL;
    const Vec3& f = J(cur_.j, foot_j);
    if (cur_.carried[static_cast<std::size_t>(idx(foot_j))] != 0) {
      cur_.still[s] = 0;
      continue;
    }
    // A stance foot stands no higher than the other (a swinging foot turns
    // about in the air).
    const double rise = f.z() - J(cur_.j, side == 1 ? Joint::kFootL : Joint::kFootR).z();
    const bool still = across(f, J(prev_.j, foot_j)) < step && rise <= options_.foot_plant_rise;
    cur_.still[s] = still ? cur_.still[s] + 1 : 0;
    // An ankle that left its plant (its leg found elsewhere) drops it.
    if (cur_.planted[s] && across(f, cur_.plant[s]) > 2 * r) cur_.planted[s] = false;
    if (!cur_.planted[s]) {
      cur_.plant_size[s] = 0;
      cur_.plant_cells[s].clear();
    }
    if (cur_.still[s] >= options_.foot_plant_frames) {
      cur_.planted[s] = true;
      cur_.plant[s] = f;
    }
  }
}

Eigen::Vector3d Tracker::hip_prior(bool right) const {
  const double hs = right ? options_.hip_half_width_ratio : -options_.hip_half_width_ratio;
  return cur_.b + cur_.t2d * body_.hip_drop + cur_.l2r * hs * body_.stature +
         cur_.b2f * body_.hip_forward;
}

bool Tracker::legs_lost() const {
  if (options_.leg_reset_ratio <= 0) return false;
  const double reach = options_.leg_reset_ratio * body_.thigh;
  for (const bool right : {false, true}) {
    const Vec3& knee = J(cur_.j, right ? Joint::kKneeR : Joint::kKneeL);
    if ((knee - hip_prior(right)).norm() > reach) return true;
  }
  return false;
}

const Components& Tracker::label_below(double cut) {
  const Point3f bf = cur_.b.cast<float>();
  const Point3f df = cur_.t2d.cast<float>();
  const auto cutf = static_cast<float>(cut);
  labelled_cut_ = cut;
  set_c_.clear();
  tmp_ids_.clear();
  for (std::size_t k = 0; k < pts_.size(); ++k) {
    if (active_[k] != 0 && (pts_[k] - bf).dot(df) > cutf) {
      set_c_.push_back(static_cast<std::uint32_t>(k));
      tmp_ids_.push_back(ids_[k]);
    }
  }
  // hand_comps_ is free: the hands are done with it this frame.
  labeler_.label(grid_, tmp_ids_, hand_comps_, static_cast<std::size_t>(options_.min_component));
  return hand_comps_;
}

bool Tracker::upper_thigh_lateral(std::span<const std::uint32_t> comp, double cut,
                                  double& lat) const {
  // The upper thigh: the component's voxels within a tenth of L_stat below the cut.
  const Point3f bf = cur_.b.cast<float>();
  const Point3f df = cur_.t2d.cast<float>();
  const Point3f lf = cur_.l2r.cast<float>();
  const auto band = static_cast<float>(cut + 0.1 * body_.stature);
  double sum = 0;
  int n = 0;
  for (std::uint32_t m : comp) {
    const Point3f q = pts_[set_c_[m]] - bf;
    if (q.dot(df) < band) {
      sum += q.dot(lf);
      ++n;
    }
  }
  if (n < options_.min_component) return false;
  lat = sum / n;
  return true;
}

namespace {

// The two largest of at least two components (a the larger), each at least
// a tenth of total voxels; false if the smaller is not.
bool two_largest(const Components& c, std::size_t total, std::size_t& a, std::size_t& b) {
  a = 0;
  b = 1;
  if (c.size(b) > c.size(a)) std::swap(a, b);
  for (std::size_t k = 2; k < c.count(); ++k) {
    if (c.size(k) > c.size(a)) {
      b = a;
      a = k;
    } else if (c.size(k) > c.size(b)) {
      b = k;
    }
  }
  return c.size(b) * 10 >= total;
}

}  // namespace

bool Tracker::feet_from_leg_components(Eigen::Vector3d (&foot)[2], Eigen::Vector3d (&knee)[2],
                                       bool (&folded)[2]) {
  folded[0] = folded[1] = false;
  const double cut = body_.crotch_drop + grid_.voxel_size().z();
  const Components& legs = label_below(cut);
  if (set_c_.empty() || legs.count() < 2) return false;
  // The two largest components, each at least a tenth of the voxels below the cut.
  std::size_t a = 0, b = 0;
  if (!two_largest(legs, set_c_.size(), a, b)) return false;
  // Sides: each component's mean offset along D_l2r (a raised thigh leaves
  // no upper thigh below the cut), either side of the midline and apart.
  double lat[2] = {0, 0};
  for (int i = 0; i < 2; ++i) {
    const auto comp = legs.component(i == 0 ? a : b);
    for (std::uint32_t m : comp) lat[i] += (pts_[set_c_[m]].cast<double>() - cur_.b).dot(cur_.l2r);
    lat[i] /= static_cast<double>(comp.size());
  }
  if (std::abs(lat[0] - lat[1]) < 0.04) return false;
  const Vec3 p = cur_.p;
  // A leg running out of the volume (a walk-in's trailing leg) has no far
  // end to take.
  if (at_side_face(set_c_)) return false;
  // The far end from the pelvis cap: the voxel farthest from it.
  double far[2] = {0, 0};
  for (int i = 0; i < 2; ++i) {
    for (std::uint32_t m : legs.component(i == 0 ? a : b)) {
      far[i] = std::max(far[i], (pts_[set_c_[m]].cast<double>() - p).norm());
    }
  }
  // A leg about straight: a folded one (a thigh raised, its calf tucked
  // under) would start from a straight guess through its knee. At most one
  // folded leg, found by the search.
  const double reach = options_.warm_init_leg_reach * (body_.thigh + body_.calf);
  const bool short0 = far[0] < reach;
  const bool short1 = far[1] < reach;
  if ((short0 && short1) || ((short0 || short1) && options_.warm_init_folded_fit <= 0)) {
    return false;
  }
  for (int i = 0; i < 2; ++i) {
    const auto comp = legs.component(i == 0 ? a : b);
    const int slot = lat[i] > lat[1 - i] ? 0 : 1;
    if (i == 0 ? short0 : short1) {
      fold_ids_.clear();
      for (std::uint32_t m : comp) fold_ids_.push_back(set_c_[m]);
      if (!fit_folded_leg(fold_ids_, slot == 0, knee[slot], foot[slot])) return false;
      folded[slot] = true;
      continue;
    }
    // The centroid of the voxels within 0.05 L_stat of the far end (a
    // raised foot, or a foot down).
    const double near = far[i] - 0.05 * body_.stature;
    Vec3 s = Vec3::Zero();
    int n = 0;
    for (std::uint32_t m : comp) {
      const Vec3 q = pts_[set_c_[m]].cast<double>();
      if ((q - p).norm() >= near) {
        s += q;
        ++n;
      }
    }
    foot[slot] = s / std::max(n, 1);
  }
  return true;
}

bool Tracker::at_side_face(std::span<const std::uint32_t> ids) const {
  const Vec3 vs = grid_.voxel_size();
  const Vec3 lo = grid_.min + 1.5 * vs;
  const Vec3 hi = grid_.max - 1.5 * vs;
  return std::any_of(ids.begin(), ids.end(), [&](std::uint32_t k) {
    const Point3f& q = pts_[k];
    return q.x() < lo.x() || q.x() > hi.x() || q.y() < lo.y() || q.y() > hi.y();
  });
}

bool Tracker::votes_right(std::span<const std::uint32_t> comp, const Point3f (&seg)[4][2]) const {
  long right = 0;
  long left = 0;
  for (std::uint32_t m : comp) {
    const Point3f& q = pts_[set_c_[m]];
    const float dl = std::min(distance_to_segment_sq(q, seg[0][0], seg[0][1]),
                              distance_to_segment_sq(q, seg[1][0], seg[1][1]));
    const float dr = std::min(distance_to_segment_sq(q, seg[2][0], seg[2][1]),
                              distance_to_segment_sq(q, seg[3][0], seg[3][1]));
    (dr < dl ? right : left) += 1;
  }
  return right > left;
}

int Tracker::refit_folded_legs() {
  const double cut = body_.crotch_drop + grid_.voxel_size().z();
  // This frame's split of the legs labelled the same voxels, unless the
  // feet's plants took the buffers since.
  const Components& legs = labelled_cut_ == cut ? hand_comps_ : label_below(cut);
  if (set_c_.empty() || legs.count() < 2) return 0;
  std::size_t ab[2] = {0, 0};
  if (!two_largest(legs, set_c_.size(), ab[0], ab[1])) return 0;
  // Each component's reach from the pelvis cap (squared).
  const Point3f p = cur_.p.cast<float>();
  float far2[2] = {0, 0};
  for (int i = 0; i < 2; ++i) {
    for (std::uint32_t m : legs.component(ab[i])) {
      far2[i] = std::max(far2[i], (pts_[set_c_[m]] - p).squaredNorm());
    }
  }
  const auto reach = static_cast<float>(options_.warm_init_leg_reach * (body_.thigh + body_.calf));
  // Exactly one leg folded.
  if ((far2[0] < reach * reach) == (far2[1] < reach * reach)) return 0;
  const int i = far2[0] < reach * reach ? 0 : 1;
  // Each component's side by a vote of its voxels for the nearer of the
  // previous frame's legs (a folded leg swung across the standing one lies
  // on its far side); the two must differ.
  const Point3f seg[4][2] = {
      {J(prev_.j, Joint::kHipL).cast<float>(), J(prev_.j, Joint::kKneeL).cast<float>()},
      {J(prev_.j, Joint::kKneeL).cast<float>(), J(prev_.j, Joint::kFootL).cast<float>()},
      {J(prev_.j, Joint::kHipR).cast<float>(), J(prev_.j, Joint::kKneeR).cast<float>()},
      {J(prev_.j, Joint::kKneeR).cast<float>(), J(prev_.j, Joint::kFootR).cast<float>()}};
  const auto comp = legs.component(ab[i]);
  const bool right = votes_right(comp, seg);
  if (votes_right(legs.component(ab[1 - i]), seg) == right) return 0;
  Vec3 knee, foot;
  fold_ids_.clear();
  for (std::uint32_t m : comp) fold_ids_.push_back(set_c_[m]);
  if (!fit_folded_leg(fold_ids_, right, knee, foot)) return 0;
  place_folded_leg(right, knee, foot);
  return 1;
}

void Tracker::place_folded_leg(bool right, const Vec3& knee, const Vec3& foot) {
  // The bones at the body's lengths (the search's knee lies at 0.9-1.2
  // L_thigh from the prior, its foot at 0.85-1.1 L_calf): the ankle along
  // the calf found, the hip towards the prior, as from the usual fit.
  const Vec3 up = -cur_.t2d;
  J(cur_.j, right ? Joint::kKneeR : Joint::kKneeL) = knee;
  J(cur_.j, right ? Joint::kFootR : Joint::kFootL) = knee + unit_or(foot - knee, -up) * body_.calf;
  J(cur_.j, right ? Joint::kHipR : Joint::kHipL) =
      knee + unit_or(hip_prior(right) - knee, up) * body_.thigh;
}

bool Tracker::refit_displaced_leg() {
  // A leg whose usual fit hangs its hip far from the pelvis frame's (the
  // knee found where it is not: a folded leg's foot touching the standing
  // leg leaves one component below the crotch, and the calf set's axis
  // runs along the raised thigh) is searched for over the legs' voxels:
  // the one whose hip lies farther, past folded_leg_hip_shift.
  double d2[2];
  for (int side = 0; side < 2; ++side) {
    const bool right = side == 1;
    d2[side] = (J(cur_.j, right ? Joint::kHipR : Joint::kHipL) - hip_prior(right)).squaredNorm();
  }
  const bool right = d2[1] > d2[0];
  const double shift = options_.folded_leg_hip_shift * body_.stature;
  if (d2[right ? 1 : 0] <= shift * shift) return false;
  // The other leg about straight (its foot at warm_init_leg_reach of the
  // leg from its hip, as below the crotch): in a crouch both legs fold.
  const Vec3 other[3] = {J(cur_.j, right ? Joint::kHipL : Joint::kHipR),
                         J(cur_.j, right ? Joint::kKneeL : Joint::kKneeR),
                         J(cur_.j, right ? Joint::kFootL : Joint::kFootR)};
  const double reach = options_.warm_init_leg_reach * (body_.thigh + body_.calf);
  if ((other[2] - other[0]).squaredNorm() < reach * reach) return false;
  // All the legs' voxels, scored against this leg's bones and the other
  // leg's as fitted: the folded foot's voxels may have gone to the other
  // leg's sets.
  fold_ids_.clear();
  for (const auto& set : leg_sets_) fold_ids_.insert(fold_ids_.end(), set.begin(), set.end());
  // Legs running out of the volume (walking in) are cut short, not folded.
  if (at_side_face(fold_ids_)) return false;
  Vec3 knee, foot;
  if (!fit_folded_leg(fold_ids_, right, knee, foot, other)) return false;
  place_folded_leg(right, knee, foot);
  return true;
}

bool Tracker::fit_folded_leg(std::span<const std::uint32_t> comp, bool right, Vec3& knee,
                             Vec3& foot, const Vec3* other) {
  const double h = body_.stature;
  const Vec3 hip = hip_prior(right);
  const Point3f hipf = hip.cast<float>();
  // The hull's occupancy, to keep both bones inside it: the input's, or
  // the voxels the tracker was given.
  const Occupancy* occ = hull_;
  if (occ == nullptr) {
    if (!(fold_occ_.spec() == grid_) || fold_occ_.words().empty()) fold_occ_.reset(grid_);
    fold_occ_.clear();
    for (std::uint32_t id : ids_) fold_occ_.set(id);
    occ = &fold_occ_;
  }
  const Vec3 vs = grid_.voxel_size();
  const auto inside = [&](const Vec3& q) {
    Eigen::Vector3i v;
    return grid_.locate(q, &v) && occ->get(v.x(), v.y(), v.z());
  };
  // The share of a bone inside the hull from `from` of its length on (the
  // thigh's hip end lies in the pelvis), one sample a voxel.
  const double step = vs.minCoeff();
  const auto inside_share = [&](const Vec3& a, const Vec3& b, double from) {
    const double len = (b - a).norm();
    const int n = std::max(2, static_cast<int>(std::ceil(len * (1 - from) / step)));
    int in = 0;
    for (int k = 0; k <= n; ++k) in += inside(a + (b - a) * (from + (1 - from) * k / n)) ? 1 : 0;
    return static_cast<double>(in) / (n + 1);
  };
  // Knees at kRadius L_thigh from the hip's prior, over kDirs directions
  // spread evenly on the sphere, with the thigh inside the hull; feet among
  // the voxels at 0.85-1.1 L_calf from the knee (at most kCand, evenly
  // strided), with the calf inside the hull. Each pair is scored by at most
  // kScored of the voxels: the mean of their squared distances to the
  // nearer bone, each capped (fold_cap_).
  constexpr int kDirs = 512;
  constexpr int kRadii = 3;
  constexpr std::array<double, kRadii> kRadius = {0.9, 1.05, 1.2};
  constexpr std::size_t kCand = 40;
  constexpr std::size_t kScored = 300;
  // A knee bends by at most 145 degrees: the calf at least 35 degrees from
  // the thigh (a foot among the thigh's own voxels would fold the calf
  // back along it).
  constexpr float kFoldCos = 0.82F;
  const auto calf_lo = static_cast<float>(0.85 * body_.calf);
  const auto calf_hi = static_cast<float>(1.1 * body_.calf);
  const auto cap2 = static_cast<float>(0.01 * h * h);
  fold_pts_.clear();
  const std::size_t stride = std::max<std::size_t>(1, (comp.size() + kScored - 1) / kScored);
  for (std::size_t m = 0; m < comp.size(); m += stride) fold_pts_.push_back(pts_[comp[m]]);
  if (fold_pts_.empty()) return false;
  // Each scored voxel's cap: (0.1 L_stat)^2, or less when the other leg's
  // bones (hip, knee, foot) lie nearer it.
  fold_cap_.assign(fold_pts_.size(), cap2);
  if (other != nullptr) {
    const Point3f o0 = other[0].cast<float>();
    const Point3f o1 = other[1].cast<float>();
    const Point3f o2 = other[2].cast<float>();
    for (std::size_t i = 0; i < fold_pts_.size(); ++i) {
      fold_cap_[i] = std::min({cap2, distance_to_segment_sq(fold_pts_[i], o0, o1),
                               distance_to_segment_sq(fold_pts_[i], o1, o2)});
    }
  }
  float best = std::numeric_limits<float>::max();
  const double golden = std::numbers::pi * (3 - std::sqrt(5.0));
  for (int d = 0; d < kDirs * kRadii; ++d) {
    const int e = d % kDirs;
    const double z = 1 - (2 * e + 1) / static_cast<double>(kDirs);
    const double r = std::sqrt(1 - z * z);
    const Vec3 u(r * std::cos(golden * e), r * std::sin(golden * e), z);
    const Vec3 k = hip + kRadius[d / kDirs] * body_.thigh * u;
    if (!inside(k) || inside_share(hip, k, 0.3) < 0.8) continue;
    const Point3f kf = k.cast<float>();
    fold_feet_.clear();
    for (std::uint32_t m : comp) {
      const Point3f& q = pts_[m];
      const float dq = (q - kf).norm();
      if (dq > calf_lo && dq < calf_hi) fold_feet_.push_back(q);
    }
    const std::size_t nf = fold_feet_.size();
    const std::size_t take = std::min(nf, kCand);
    const Point3f to_hip = (hipf - kf).normalized();
    for (std::size_t c = 0; c < take; ++c) {
      const Point3f& f = fold_feet_[c * nf / take];
      if (to_hip.dot((f - kf).normalized()) > kFoldCos) continue;
      if (inside_share(k, f.cast<double>(), 0) < 0.7) continue;
      float sum = 0;
      for (std::size_t i = 0; i < fold_pts_.size(); ++i) {
        const Point3f& q = fold_pts_[i];
        sum += std::min(
            {distance_to_segment_sq(q, hipf, kf), distance_to_segment_sq(q, kf, f), fold_cap_[i]});
        if (sum >= best) break;
      }
      if (sum < best) {
        best = sum;
        knee = k;
        foot = f.cast<double>();
      }
    }
  }
  if (best == std::numeric_limits<float>::max()) return false;
  const double rms = std::sqrt(static_cast<double>(best) / static_cast<double>(fold_pts_.size()));
  return rms <= options_.warm_init_folded_fit * h;
}

bool Tracker::split_legs_below_crotch(const Point3f (&seg)[4][2]) {
  const double cut = body_.crotch_drop + grid_.voxel_size().z();
  const Components& legs = label_below(cut);
  if (set_c_.empty() || legs.count() < 2) return false;
  // The two largest components, each at least a tenth of the voxels below the cut.
  std::size_t a = 0, b = 0;
  if (!two_largest(legs, set_c_.size(), a, b)) return false;
  // Sides from the upper thighs.
  double lat[2] = {0, 0};
  bool thighs = true;
  for (int i = 0; i < 2; ++i) {
    thighs = thighs && upper_thigh_lateral(legs.component(i == 0 ? a : b), cut, lat[i]);
  }
  // Either side of the midline, and clearly apart.
  thighs = thighs && lat[0] * lat[1] < 0 && std::abs(lat[0] - lat[1]) >= 0.04;
  std::int8_t side[2] = {0, 0};  // 0 left, 1 right (l2r points right)
  if (thighs) {
    for (int i = 0; i < 2; ++i) side[i] = static_cast<std::int8_t>(lat[i] > 0 ? 1 : 0);
  } else if (options_.legs_split_vote) {
    // The upper thighs do not tell (a thigh raised above the band below
    // the cut, or both on one side of the midline in a crossed stance):
    // each component goes to the leg whose (predicted) segments are nearer
    // most of its voxels, when the two components choose different legs.
    for (int i = 0; i < 2; ++i) {
      side[i] = static_cast<std::int8_t>(votes_right(legs.component(i == 0 ? a : b), seg) ? 1 : 0);
    }
    if (side[0] == side[1]) return false;
  } else {
    return false;
  }
  // Below the cut, the voxels in neither leg's component are strays (a
  // ghost of the hull, a piece of a leg): only near a leg's segments do
  // they count for it (leg_stray_radius).
  if (options_.leg_stray_radius > 0) {
    for (std::uint32_t k : set_c_) leg_side_[k] = kStrayBelowCrotch;
  }
  for (int i = 0; i < 2; ++i) {
    for (std::uint32_t m : legs.component(i == 0 ? a : b)) leg_side_[set_c_[m]] = side[i];
  }
  return true;
}

// ------------------------------------------------------------ the frame ---

bool Tracker::estimate(bool init, PoseResult& out) {
  cur_ = prev_;
  if (init) {
    cur_.carried.fill(0);
    cur_.width_pending_n = 0;  // a new track's widths start afresh
  }
  std::fill(active_.begin(), active_.end(), 1);
  if (!fit_head(init, out)) return false;
  if (!fit_torso(init, out)) return false;
  if (!fit_hands(init, out)) return false;
  arm_swapped_ = false;
  fit_shoulders();
  out.arm_swap = arm_swapped_;
  if (init) {
    // Legs initialisation writes coarse guesses into prev_.
    prev_.j = cur_.j;
  }
  const std::size_t knees_before = knees_local_.size();
  const std::size_t feet_before = feet_local_.size();
  const std::size_t hips_before = hip_forwards_.size();
  if (!fit_legs(init, out)) return false;
  if (!init && legs_lost()) {
    // Found again from the foot components, as at initialisation (which
    // writes its coarse legs into prev_); kept as they were if the feet
    // are joined on this frame.
    const Pose cur = cur_;
    const Joints15 prev = prev_.j;
    const bool split = out.legs_split;
    const auto reason = out.reason;
    const bool measuring = measuring_;
    measuring_ = false;  // this frame's legs were measured once already
    out.legs_split = false;
    out.legs_reset = fit_legs(true, out);
    measuring_ = measuring;
    if (out.legs_reset) {
      // The lost legs' knees and ankles measure nothing (a refine frame's
      // samples were taken from them).
      knees_local_.resize(knees_before);
      feet_local_.resize(feet_before);
      hip_forwards_.resize(hips_before);
      // No motion to predict the next frame's legs from (leg_prediction).
      for (Joint k : {Joint::kHipL, Joint::kKneeL, Joint::kFootL, Joint::kHipR, Joint::kKneeR,
                      Joint::kFootR}) {
        J(prev_.j, k) = J(cur_.j, k);
      }
    } else {
      cur_ = cur;
      prev_.j = prev;
      out.legs_split = split;
    }
    out.reason = reason;
  }
  return true;
}

bool Tracker::bones_plausible() const {
  // Bones not fixed by construction: neck-shoulder and pelvis-hip.
  int bad = 0;
  for (std::size_t b = 0; b < kBones.size(); ++b) {
    const auto [a, c] = kBones[b];
    const bool free_bone =
        (a == Joint::kNeck && (c == Joint::kShoulderL || c == Joint::kShoulderR)) ||
        a == Joint::kPelvis;
    if (!free_bone || bone_ref_[b] <= 0) continue;
    const double len = (J(cur_.j, c) - J(cur_.j, a)).norm();
    if (std::abs(len - bone_ref_[b]) > options_.bone_tolerance * bone_ref_[b] + 0.05) ++bad;
  }
  return bad < 2;
}

PoseResult Tracker::update(const TrackerInput& in) {
  PoseResult out;
  out.frame = in.frame;
  out.state = ever_tracked_ ? TrackState::kLost : TrackState::kInit;
  bool ok = load(in, out);
  if (ok && !have_track_) {
    // Shorter than the warm band: soon after a loss, the volume not emptied
    // since (the body is this track's, as for crouching below), a kneel or
    // a lunge if the torso is upright (warm_reinit_upright_below).
    const double measured = measured_body_.stature;
    const bool upright_only = ever_tracked_ && reinit_waited_ < options_.reinit_wait_frames &&
                              stature_now_ <= (1 - options_.warm_reinit_below) * measured;
    warm_init_ = (options_.warm_reinit || known_body_) && have_measured_body_ &&
                 stature_now_ > (1 - (upright_only ? options_.warm_reinit_upright_below
                                                   : options_.warm_reinit_below)) *
                                    measured &&
                 stature_now_ < (1 + options_.warm_reinit_above) * measured;
    // After a loss (not before this tracker's first track: a body given
    // beforehand may be someone else's).
    const bool crouching = ever_tracked_ && have_measured_body_ &&
                           options_.reinit_height_ratio > 0 &&
                           stature_now_ < options_.reinit_height_ratio * measured_body_.stature &&
                           reinit_waited_ < options_.reinit_wait_frames;
    reinit_waited_ = std::min(reinit_waited_ + 1, options_.reinit_wait_frames);
    if (stature_now_ < options_.min_stature || stature_now_ > options_.max_stature) {
      out.reason = "height out of range for the initialisation pose";
      ok = false;
    } else if (crouching && !warm_init_) {
      out.reason = "shorter than the measured body (crouching?): waiting for it to stand";
      ok = false;
    } else if (warm_init_) {
      body_ = measured_body_;
      measuring_ = false;
      ok = estimate(true, out);
      if (ok && upright_only &&
          std::acos(std::clamp(-cur_.t2d.z(), -1.0, 1.0)) > options_.warm_reinit_upright_tilt) {
        out.reason = "shorter than the measured body and the torso not upright: waiting";
        ok = false;
      }
      out.warm_init = ok;
      if (ok) {
        for (std::size_t b = 0; b < kBones.size(); ++b) {
          bone_ref_[b] = (J(cur_.j, kBones[b][1]) - J(cur_.j, kBones[b][0])).norm();
        }
        filter_.reset();
      }
    } else {
      shoulder_widths_.clear();
      shoulder_widths_hung_.clear();
      shoulder_tops_.clear();
      for (auto& w : arm_totals_) w.fill(0);
      arm_frames_ = 0;
      crotch_drops_.clear();
      crowns_.clear();
      hip_forwards_.clear();
      knees_local_.clear();
      feet_local_.clear();
      foot_reaches_.clear();
      set_body(stature_now_);
      measuring_ = true;
      ok = estimate(true, out);
      if (ok) {
        for (std::size_t b = 0; b < kBones.size(); ++b) {
          bone_ref_[b] = (J(cur_.j, kBones[b][1]) - J(cur_.j, kBones[b][0])).norm();
        }
        frames_since_init_ = 0;
        shoulder_wait_ = 0;
        stature_sum_ = 0;
        have_measured_body_ = false;
        known_body_ = false;
        shoulder_widths_.clear();
        shoulder_widths_hung_.clear();
        shoulder_tops_.clear();
        filter_.reset();
      }
    }
    warm_init_ = false;
  } else if (ok) {
    measuring_ = frames_since_init_ < options_.refine_frames;
    ok = estimate(false, out);
    // While the body is measured (refine frames) the free bones follow it.
    if (ok && !measuring_ && !bones_plausible()) {
      out.reason = "bone lengths violated";
      ok = false;
    }
  }
  if (ok) {
    reinit_waited_ = 0;
    // A frame tracked after a tracked frame gives the legs' last motion.
    have_prev2_ = have_track_;
    prev2_j_ = prev_.j;
    have_track_ = true;
    ever_tracked_ = true;
    prev_ = cur_;
    last_good_ = cur_.j;
    face_ = new_face_;
    out.state = TrackState::kTracking;
    // Refine the body dimensions over the first frames of a track (while the
    // person stands about as tall as at initialisation), then keep them.
    if (frames_since_init_ < options_.refine_frames &&
        std::abs(stature_now_ - body_.stature) < 0.05 * body_.stature) {
      stature_sum_ += stature_now_;
      ++frames_since_init_;
      if (options_.measure_shoulders) {
        double hung = -1;
        const double w = shoulder_extent(&hung);
        if (w > 0) shoulder_widths_.push_back(w);
        if (hung > 0) shoulder_widths_hung_.push_back(hung);
        if (options_.measure_shoulder_drop) {
          shoulder_tops_.emplace_back();
          shoulder_tops(shoulder_tops_.back());
        }
      }
      if (options_.measure_crotch) {
        const double c = crotch_extent();
        if (c > 0) crotch_drops_.push_back(c);
      }
      if (options_.neck_crown_margin_ratio >= 0 && crown_ > 0) crowns_.push_back(crown_);
      set_body(stature_sum_ / frames_since_init_, frames_since_init_ == options_.refine_frames);
      // The free bones' references follow the measured body while it is
      // refined (the shoulders' width and the pelvis move to the subject's).
      for (std::size_t b = 0; b < kBones.size(); ++b) {
        bone_ref_[b] = (J(cur_.j, kBones[b][1]) - J(cur_.j, kBones[b][0])).norm();
      }
      if (frames_since_init_ == options_.refine_frames) {
        measured_body_ = body_;
        have_measured_body_ = true;
        const bool open =
            options_.measure_shoulders && options_.shoulder_extent_hand_drop_ratio > 0 &&
            shoulder_widths_hung_.size() < static_cast<std::size_t>(options_.shoulder_hung_frames);
        shoulder_wait_ = open ? options_.shoulder_hung_wait_frames : 0;
      }
    } else if (shoulder_wait_ > 0 &&
               std::abs(stature_now_ - body_.stature) < 0.05 * body_.stature) {
      // The refine frames never saw the arms hang: their hung widths, now.
      --shoulder_wait_;
      double hung = -1;
      static_cast<void>(shoulder_extent(&hung));
      if (hung > 0) shoulder_widths_hung_.push_back(hung);
      if (shoulder_widths_hung_.size() >= static_cast<std::size_t>(options_.shoulder_hung_frames)) {
        set_body(body_.stature, true);
        for (std::size_t b = 0; b < kBones.size(); ++b) {
          bone_ref_[b] = (J(cur_.j, kBones[b][1]) - J(cur_.j, kBones[b][0])).norm();
        }
        measured_body_ = body_;
        shoulder_wait_ = 0;
      }
    }
  } else {
    have_track_ = false;
  }
  out.has_joints = ever_tracked_;
  out.body = body_;
  out.body_frames = frames_since_init_;
  out.body_final = frames_since_init_ >= options_.refine_frames && shoulder_wait_ == 0;
  out.back_to_front = prev_.b2f;
  out.left_to_right = prev_.l2r;
  if (ever_tracked_) {
    // While lost, the last tracked pose is shown (flagged untracked), not a
    // half-finished initialisation attempt.
    out.joints = last_good_;
    for (int k = 0; k < kNumJoints; ++k) {
      out.tracked[static_cast<std::size_t>(k)] =
          ok && prev_.carried[static_cast<std::size_t>(k)] <= options_.max_carry_frames;
    }
    if (options_.filter) {
      out.joints = ok ? filter_.apply(prev_.j, 1.0 / options_.fps) : out.joints;
    }
  }
  if (!ok) filter_.reset();
  return out;
}

}  // namespace hullcap
