#include "actors/tracking/tracker_options.hpp"

#include "runtime/core/error.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <variant>

namespace hullcap {
namespace {

using Field = std::variant<double TrackerOptions::*, int TrackerOptions::*, bool TrackerOptions::*>;

struct Named {
  const char* name;
  Field field;
};

// Every numeric or boolean field of TrackerOptions except the filter's.
constexpr Named kFields[] = {
    {"use_hull", &TrackerOptions::use_hull},
    {"head_radius_ratio", &TrackerOptions::head_radius_ratio},
    {"torso_length_ratio", &TrackerOptions::torso_length_ratio},
    {"torso_radius_ratio", &TrackerOptions::torso_radius_ratio},
    {"forearm_ratio", &TrackerOptions::forearm_ratio},
    {"arm_ratio", &TrackerOptions::arm_ratio},
    {"thigh_ratio", &TrackerOptions::thigh_ratio},
    {"leg_length_quantile", &TrackerOptions::leg_length_quantile},
    {"calf_ratio", &TrackerOptions::calf_ratio},
    {"reach_ratio", &TrackerOptions::reach_ratio},
    {"feet_height_ratio", &TrackerOptions::feet_height_ratio},
    {"head_joint_ratio", &TrackerOptions::head_joint_ratio},
    {"pelvis_ratio", &TrackerOptions::pelvis_ratio},
    {"hand_to_elbow_ratio", &TrackerOptions::hand_to_elbow_ratio},
    {"ankle_height_ratio", &TrackerOptions::ankle_height_ratio},
    {"foot_clear_ratio", &TrackerOptions::foot_clear_ratio},
    {"pointed_foot_fraction", &TrackerOptions::pointed_foot_fraction},
    {"pointed_foot_min_tilt", &TrackerOptions::pointed_foot_min_tilt},
    {"pointed_toe_end_ratio", &TrackerOptions::pointed_toe_end_ratio},
    {"foot_window_ratio", &TrackerOptions::foot_window_ratio},
    {"shoulder_prior_weight", &TrackerOptions::shoulder_prior_weight},
    {"shoulder_drop_ratio", &TrackerOptions::shoulder_drop_ratio},
    {"shoulder_half_width_ratio", &TrackerOptions::shoulder_half_width_ratio},
    {"measure_shoulders", &TrackerOptions::measure_shoulders},
    {"shoulder_surface_ratio", &TrackerOptions::shoulder_surface_ratio},
    {"measure_shoulder_drop", &TrackerOptions::measure_shoulder_drop},
    {"shoulder_top_ratio", &TrackerOptions::shoulder_top_ratio},
    {"shoulder_extent_max_ratio", &TrackerOptions::shoulder_extent_max_ratio},
    {"shoulder_extent_hand_drop_ratio", &TrackerOptions::shoulder_extent_hand_drop_ratio},
    {"shoulder_hung_frames", &TrackerOptions::shoulder_hung_frames},
    {"shoulder_hung_wait_frames", &TrackerOptions::shoulder_hung_wait_frames},
    {"arm_min_frames", &TrackerOptions::arm_min_frames},
    {"elbow_ik", &TrackerOptions::elbow_ik},
    {"elbow_candidates", &TrackerOptions::elbow_candidates},
    {"elbow_outward_weight", &TrackerOptions::elbow_outward_weight},
    {"elbow_guess_weight", &TrackerOptions::elbow_guess_weight},
    {"elbow_outward_score", &TrackerOptions::elbow_outward_score},
    {"elbow_shoulder_shift_ratio", &TrackerOptions::elbow_shoulder_shift_ratio},
    {"elbow_shoulder_margin", &TrackerOptions::elbow_shoulder_margin},
    {"torso_width_heading", &TrackerOptions::torso_width_heading},
    {"torso_section_ratio", &TrackerOptions::torso_section_ratio},
    {"width_slab_top_ratio", &TrackerOptions::width_slab_top_ratio},
    {"width_slab_bottom_ratio", &TrackerOptions::width_slab_bottom_ratio},
    {"width_min_off", &TrackerOptions::width_min_off},
    {"width_weak_only", &TrackerOptions::width_weak_only},
    {"width_max_turn", &TrackerOptions::width_max_turn},
    {"width_mirror_margin", &TrackerOptions::width_mirror_margin},
    {"width_near_best", &TrackerOptions::width_near_best},
    {"width_spread_check", &TrackerOptions::width_spread_check},
    {"width_recover_frames", &TrackerOptions::width_recover_frames},
    {"width_recover_step", &TrackerOptions::width_recover_step},
    {"collide_continuity_margin", &TrackerOptions::collide_continuity_margin},
    {"init_collide_apart_ratio", &TrackerOptions::init_collide_apart_ratio},
    {"init_min_skin_component", &TrackerOptions::init_min_skin_component},
    {"arm_swap_margin", &TrackerOptions::arm_swap_margin},
    {"hands_outside_head", &TrackerOptions::hands_outside_head},
    {"hand_head_clearance", &TrackerOptions::hand_head_clearance},
    {"init_one_hand_side", &TrackerOptions::init_one_hand_side},
    {"warm_reinit_upright_below", &TrackerOptions::warm_reinit_upright_below},
    {"warm_reinit_upright_tilt", &TrackerOptions::warm_reinit_upright_tilt},
    {"measure_arms", &TrackerOptions::measure_arms},
    {"shoulder_depth_centre", &TrackerOptions::shoulder_depth_centre},
    {"crotch_max_ratio", &TrackerOptions::crotch_max_ratio},
    {"crotch_prior_ratio", &TrackerOptions::crotch_prior_ratio},
    {"measure_arms_colliding", &TrackerOptions::measure_arms_colliding},
    {"hip_prior_weight", &TrackerOptions::hip_prior_weight},
    {"measure_hip_forward", &TrackerOptions::measure_hip_forward},
    {"hip_forward_max_tilt", &TrackerOptions::hip_forward_max_tilt},
    {"hip_forward_gap_ratio", &TrackerOptions::hip_forward_gap_ratio},
    {"hip_forward_slab_ratio", &TrackerOptions::hip_forward_slab_ratio},
    {"hip_forward_max_ratio", &TrackerOptions::hip_forward_max_ratio},
    {"hip_drop_ratio", &TrackerOptions::hip_drop_ratio},
    {"hip_half_width_ratio", &TrackerOptions::hip_half_width_ratio},
    {"measure_crotch", &TrackerOptions::measure_crotch},
    {"pelvis_above_crotch_ratio", &TrackerOptions::pelvis_above_crotch_ratio},
    {"hip_above_crotch_ratio", &TrackerOptions::hip_above_crotch_ratio},
    {"measure_thigh", &TrackerOptions::measure_thigh},
    {"min_head_fill", &TrackerOptions::min_head_fill},
    {"face_normal", &TrackerOptions::face_normal},
    {"face_sign_margin", &TrackerOptions::face_sign_margin},
    {"torso_depth_axis", &TrackerOptions::torso_depth_axis},
    {"torso_anisotropy", &TrackerOptions::torso_anisotropy},
    {"facing_max_step", &TrackerOptions::facing_max_step},
    {"facing_recover", &TrackerOptions::facing_recover},
    {"recover_sign_from_held", &TrackerOptions::recover_sign_from_held},
    {"recover_perp", &TrackerOptions::recover_perp},
    {"warm_reinit", &TrackerOptions::warm_reinit},
    {"neck_crown_margin_ratio", &TrackerOptions::neck_crown_margin_ratio},
    {"face_normal_min_tilt", &TrackerOptions::face_normal_min_tilt},
    {"face_normal_exit_tilt", &TrackerOptions::face_normal_exit_tilt},
    {"face_normal_min_share", &TrackerOptions::face_normal_min_share},
    {"face_normal_share_decay", &TrackerOptions::face_normal_share_decay},
    {"warm_reinit_below", &TrackerOptions::warm_reinit_below},
    {"warm_reinit_above", &TrackerOptions::warm_reinit_above},
    {"foot_plant_footprint", &TrackerOptions::foot_plant_footprint},
    {"foot_plant_footprint_rest", &TrackerOptions::foot_plant_footprint_rest},
    {"warm_init_leg_components", &TrackerOptions::warm_init_leg_components},
    {"warm_init_leg_reach", &TrackerOptions::warm_init_leg_reach},
    {"warm_init_folded_fit", &TrackerOptions::warm_init_folded_fit},
    {"folded_leg_fit", &TrackerOptions::folded_leg_fit},
    {"folded_leg_hip_shift", &TrackerOptions::folded_leg_hip_shift},
    {"second_body_ratio", &TrackerOptions::second_body_ratio},
    {"head_axis_from_neck", &TrackerOptions::head_axis_from_neck},
    {"neck_slab_ratio", &TrackerOptions::neck_slab_ratio},
    {"neck_radius_ratio", &TrackerOptions::neck_radius_ratio},
    {"head_top_below_hull_ratio", &TrackerOptions::head_top_below_hull_ratio},
    {"epsilon_head", &TrackerOptions::epsilon_head},
    {"head_axis_max_step", &TrackerOptions::head_axis_max_step},
    {"head_max_iterations", &TrackerOptions::head_max_iterations},
    {"epsilon_torso", &TrackerOptions::epsilon_torso},
    {"torso_max_iterations", &TrackerOptions::torso_max_iterations},
    {"min_skin_component", &TrackerOptions::min_skin_component},
    {"min_skin_area", &TrackerOptions::min_skin_area},
    {"min_component", &TrackerOptions::min_component},
    {"reach_slack", &TrackerOptions::reach_slack},
    {"cross_ratio", &TrackerOptions::cross_ratio},
    {"join_distance", &TrackerOptions::join_distance},
    {"leg_max_distance", &TrackerOptions::leg_max_distance},
    {"leg_stray_radius", &TrackerOptions::leg_stray_radius},
    {"hand_prediction", &TrackerOptions::hand_prediction},
    {"leg_prediction", &TrackerOptions::leg_prediction},
    {"legs_split_vote", &TrackerOptions::legs_split_vote},
    {"foot_plant_frames", &TrackerOptions::foot_plant_frames},
    {"joined_feet_width_ratio", &TrackerOptions::joined_feet_width_ratio},
    {"foot_still_step", &TrackerOptions::foot_still_step},
    {"foot_plant_radius", &TrackerOptions::foot_plant_radius},
    {"foot_plant_rise", &TrackerOptions::foot_plant_rise},
    {"leg_reset_ratio", &TrackerOptions::leg_reset_ratio},
    {"min_voxels", &TrackerOptions::min_voxels},
    {"max_edge_area", &TrackerOptions::max_edge_area},
    {"max_face_jump", &TrackerOptions::max_face_jump},
    {"bone_tolerance", &TrackerOptions::bone_tolerance},
    {"min_stature", &TrackerOptions::min_stature},
    {"max_stature", &TrackerOptions::max_stature},
    {"max_carry_frames", &TrackerOptions::max_carry_frames},
    {"carry_hands_with_torso", &TrackerOptions::carry_hands_with_torso},
    {"refine_frames", &TrackerOptions::refine_frames},
    {"init_face_margin", &TrackerOptions::init_face_margin},
    {"reinit_height_ratio", &TrackerOptions::reinit_height_ratio},
    {"reinit_wait_frames", &TrackerOptions::reinit_wait_frames},
};

}  // namespace

void set_tracker_option(TrackerOptions& options, std::string_view assignment) {
  const auto eq = assignment.find('=');
  const std::string_view name = assignment.substr(0, eq);
  const Named* f = nullptr;
  for (const Named& n : kFields) {
    if (name == n.name) f = &n;
  }
  if (eq == std::string_view::npos || f == nullptr) {
    throw Error(fmt::format("tracker option '{}': expected name=value with a known name ({})",
                            assignment, fmt::join(tracker_option_names(), ", ")));
  }
  const std::string_view text = assignment.substr(eq + 1);
  const bool is_bool = std::holds_alternative<bool TrackerOptions::*>(f->field);
  double v = 0;
  if (is_bool && (text == "true" || text == "false")) {
    v = text == "true" ? 1 : 0;
  } else {
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
    if (ec != std::errc{} || end != text.data() + text.size() || !std::isfinite(v)) {
      throw Error(fmt::format("tracker option '{}': value '{}' is not {}", name, text,
                              is_bool ? "0, 1, true or false" : "a number"));
    }
  }
  std::visit(
      [&](auto member) {
        using T = std::remove_reference_t<decltype(options.*member)>;
        if constexpr (std::is_same_v<T, double>) {
          options.*member = v;
        } else if constexpr (std::is_same_v<T, bool>) {
          if (v != 0 && v != 1) {
            throw Error(fmt::format("tracker option '{}': expected 0, 1, true or false, got {}",
                                    name, text));
          }
          options.*member = v != 0;
        } else {
          if (v != std::floor(v) || std::abs(v) > 1e9) {
            throw Error(
                fmt::format("tracker option '{}': expected an integer, got {}", name, text));
          }
          options.*member = static_cast<int>(v);
        }
      },
      f->field);
}

std::vector<std::string> tracker_option_names() {
  std::vector<std::string> names;
  for (const Named& n : kFields) names.emplace_back(n.name);
  std::sort(names.begin(), names.end());
  return names;
}

}  // namespace hullcap
