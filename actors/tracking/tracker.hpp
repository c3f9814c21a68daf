// The pose tracker of Michoud et al. (sections 3-5): automatic initialisation
// and per-frame tracking of the 15 joints from the carved hull and its skin
// voxels, with loss detection and re-initialisation. Pure algorithm: no
// threads, no flow graph; one instance per voxel stream, frames in order.
#pragma once

#include "actors/tracking/one_euro.hpp"
#include "runtime/core/joints.hpp"
#include "runtime/geometry/voxel_grid.hpp"
#include "runtime/poses/poses_io.hpp"
#include "runtime/voxelset/components.hpp"
#include "runtime/voxelset/voxel_set.hpp"

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

namespace hullcap {

struct TrackerOptions {
  // Active set: true = every carved voxel (the solid hull), false = the
  // visible surface voxels only (the paper's V_all). The solid hull gives
  // centroids and inertia axes on the limbs' axes rather than on their
  // camera-facing skin, so it is the default.
  bool use_hull = true;

  // Anthropometric ratios of the standing height L_stat: the paper's
  // (section 5) where marked, else the CMU skeletons' proportions (README).
  double head_radius_ratio = 1.0 / 16;  // R_head / L_stat (paper)
  double torso_length_ratio =
      3.0 / 8;                         // L_torso / L_stat: cylinder that segments the torso (paper)
  double torso_radius_ratio = 0.085;   // R_torso / L_stat (not in the paper; see README)
  double forearm_ratio = 1.0 / 6;      // L_farm / L_stat: sphere that collects a forearm (paper)
  double arm_ratio = 0.19;             // L_arm / L_stat: elbow to shoulder (paper: 1/6)
  double thigh_ratio = 0.25;           // L_thigh / L_stat (paper)
  double calf_ratio = 0.29;            // L_calf / L_stat: knee to ankle (paper: 1/4)
  double reach_ratio = 0.55;           // hands / arms sphere radius at B, / L_stat (paper: 1/2)
  double feet_height_ratio = 1.0 / 8;  // feet components at init lie below this, / L_stat
  // Beyond the paper: at initialisation, a single foot component at least
  // this wide across D_l2r (fraction of L_stat: two feet side by side,
  // touching) is split at the pelvis's sagittal plane into the two feet.
  // 0 = off (the paper's two foot components only).
  double joined_feet_width_ratio = 0.08;

  // Offsets from the shape features the paper finds (sphere/axis
  // intersections, cap centres, ellipsoid extrema) to the internal joint
  // centres of the truth skeleton, as ratios of L_stat (Winter's
  // anthropometric segment table; see README). 0 = the paper as written.
  double head_joint_ratio = 0.03;     // T, B at C -/+ this along the head axis (0 = R_head, paper)
  double pelvis_ratio = 0.28;         // pelvis = B + D_t2d * this * L_stat (0 = the cap, paper)
  double hand_to_elbow_ratio = 0.14;  // hand centre to elbow, / L_stat (0 = forearm_ratio, paper)
  double ankle_height_ratio = 0.039;  // ankle above the sole (Winter), / L_stat
  double foot_clear_ratio = 0.08;  // calf axis from calf voxels this far above the sole, / L_stat
  // A pointed foot (the toes on the shank's line, as in a tendu or a kick)
  // reaches farther along the shank than a flat one. The foot's reach from
  // the shank's axis (the farthest voxel within foot_window_ratio of the
  // far end) is measured on the standing refine frames; a foot that reaches
  // less than pointed_foot_fraction of that points along the shank, and its
  // ankle sits sqrt(reach0^2 - reach^2) short of the far end instead of
  // ankle_height_ratio (0 = off: the sole anchors every foot). Only on a
  // whole lower leg whose shank leans at least pointed_foot_min_tilt from
  // the vertical.
  double pointed_foot_fraction = 0.7;
  double pointed_foot_min_tilt = 0.64;  // rad (37 degrees)
  // and whose toes (the voxel farthest from the axis) lie within this of
  // the far end: a foot bent back towards the shin also reaches little.
  double pointed_toe_end_ratio = 0.035;  // / L_stat
  double foot_window_ratio = 0.15;       // / L_stat
  // Shoulders: the paper's S = E + unit(Cog(V_arm) - E) * L_arm, pulled
  // towards an anthropometric prior on the torso frame by this weight.
  double shoulder_prior_weight = 1;         // 0 = the paper, 1 = the prior's direction only
  double shoulder_drop_ratio = 0.085;       // prior: shoulders this far below B along D_t2d
  double shoulder_half_width_ratio = 0.13;  // prior: and this far to either side along D_l2r
  // Measure the shoulders' half width on this subject over the first
  // refine_frames of a track (the hull's extent across the torso at shoulder
  // height, less the arm's radius) instead of shoulder_half_width_ratio.
  bool measure_shoulders = true;
  // The shoulders at the middle of the hull's depth at their height (its
  // voxels' median along D_b2f within half the half width of the axis),
  // rather than level with B: a head carried forward of the chest puts B
  // ahead of the shoulders (the daz clips' by 2-4 cm). Only the shoulders
  // move: the elbow circles and the arm pairs keep the prior level with B
  // (moving them too changed the measured pairs and lost more at the
  // elbows than it gained).
  bool shoulder_depth_centre = true;
  double shoulder_surface_ratio = 0.03;  // joint centre inside the hull's side, / L_stat
  // A side of the hull wider than this at shoulder height is an arm held
  // out, not a shoulder (0 = every side counts), / L_stat.
  double shoulder_extent_max_ratio = 0.2;
  // The half width from the sides whose hand hangs at least this far below
  // the shoulder prior (an arm held out or raised runs through the slab at
  // shoulder height and widens it; daz/05_14 starts its track arms out),
  // when shoulder_hung_frames such widths or more were seen over the refine
  // frames; otherwise from every side. 0 = every side, / L_stat.
  double shoulder_extent_hand_drop_ratio = 0.15;
  int shoulder_hung_frames = 5;
  // Refine frames that end with fewer hung widths than shoulder_hung_frames
  // (arms held out or waving all along) leave the width
  // open: the tracked frames after them, up to this many, go on measuring
  // hung widths, and once there are enough the half width (with the drop
  // and the arm pairs read at it) is set again from them. 0 = off.
  int shoulder_hung_wait_frames = 150;
  // And the shoulders' drop below B: the top of the hull above the
  // shoulder (the outer quarter of the half width, over the refine frames;
  // a high quantile, raised arms only lift it) plus shoulder_top_ratio.
  // Off: the fixed shoulder_drop_ratio (mb/12_03's shoulders lie 0.118 L
  // below B, daz's 0.073: the fixed 0.085 put them 5 cm high on mb/12_03).
  bool measure_shoulder_drop = true;
  // The joint centre below the hull's top there, / L_stat (mb bodies 0.02,
  // daz 0.005-0.01, max 0.03 on the studio's clips).
  double shoulder_top_ratio = 0.015;

  // Elbows: the forearm-axis elbow moved onto the circle that keeps the
  // upper arm (L_arm from the shoulder prior) and the forearm (hand to elbow)
  // lengths; arms touching the torso or thighs bend the forearm axis.
  bool elbow_ik = true;
  // Where on that circle: the point whose upper arm and forearm segments run
  // through the most limb voxels (hull minus head and torso), sampled at
  // elbow_candidates angles; near-ties go to the point nearest the
  // forearm-axis elbow. Hull input only; 0 = the nearest point alone.
  int elbow_candidates = 32;
  // Near-ties also prefer an elbow out and back from the shoulder-hand line
  // (the side of a bent elbow); weight against the distance to the guess,
  // both in circle radii. 0 = the guess alone (the default since the score
  // itself weighs that side, elbow_outward_score).
  double elbow_outward_weight = 0.0;
  // The candidates' hull score less this many samples per circle radius of
  // distance from the elbow on the forearm set's own axis (0 = the hull alone).
  double elbow_guess_weight = 2.0;
  // Samples per circle radius the elbow's score gains for pointing outwards
  // and backwards from the shoulder-hand line (anatomy: the forearm flexes
  // forwards, so a bent arm's elbow points away from the body's front and
  // midline); 0 = the hull and the forearm's elbow only.
  double elbow_outward_score = 4.0;
  // The elbows' circles also tried about the shoulder prior moved this far
  // forwards and backwards along D_b2f (/ L_stat): a shoulder comes forward
  // as its arm is raised before the body, and the prior (at the torso's
  // depth) then leaves the circle off the hull's arm. A moved circle's elbow
  // is taken when it holds at least elbow_shoulder_margin more limb-voxel
  // samples (of 12) than the prior's. The shoulder joints keep their own
  // estimate, and the hands' sides are told on the prior's circles. Hull
  // input with two hands seen only. 0 = off.
  double elbow_shoulder_shift_ratio = 0.045;
  int elbow_shoulder_margin = 2;
  // Touching forearms: the paper's constant-forearm-length side test decides
  // only when the two assignments' distances to the previous hands differ
  // by less than this (m); a large value = always (the paper).
  double collide_continuity_margin = 0.05;
  // Initialisation on touching forearms (hands holding an object, arms
  // hanging at the sides joined through the pelvis) when the hands lie at
  // least this far apart across D_l2r (/ L_stat); the forearms are then
  // split by the plane halfway between the hands. 0 = the paper (two
  // distinct forearms). 0.12: a walker holding the hands before the chest
  // (held-out daz/16_36) shows them 0.11-0.15 L apart at 64³.
  double init_collide_apart_ratio = 0.12;
  // Initialisation on a hand seen by few skin voxels (a hand hanging at the
  // side, on a coarse grid): when the hands show as one blob, skin
  // components down to this size (voxels) count, and the one across D_l2r
  // from the blob that lies farthest out is the other hand. 0 = off (the
  // paper: two hands of min_skin_component / min_skin_area).
  int init_min_skin_component = 1;
  // Hands' sides checked by the arms: the hands swap when the two elbow
  // circles of the swapped assignment hold this many more limb-voxel samples
  // (of 12 per arm) than the kept one. 0 = off.
  int arm_swap_margin = 6;
  // Measure the upper arm (elbow to shoulder) and hand-to-elbow lengths over
  // the refine frames: of candidate pairs (arm 0.17-0.21, hand to elbow
  // 0.12-0.20 of L_stat: the studio's bodies and anthropometric tables; the
  // hull's evidence is flat along the split, and wider ranges let it pick
  // their corners), the one whose elbow circles hold the most limb voxels on
  // frames with two distinct hands, about shoulders at the half width
  // measured over the same frames (scored at half widths 0.05-0.17 L and
  // read at the measured one). Off: arm_ratio and hand_to_elbow_ratio.
  // Skin components centred inside the head sphere are pieces of the face
  // (split by visibility), not hands ...
  bool hands_outside_head = true;
  // ... the sphere's radius taken this many times R_head: the chin and the
  // neck below the face, cut from it by their shading, lie 1.0-1.3 R_head
  // from the sphere's centre.
  double hand_head_clearance = 1.3;
  bool measure_arms = true;
  bool measure_arms_colliding = true;  // also on frames whose two forearms touch
  // Frames of arm pair scores before the measured pair replaces the fixed
  // ratios (arm_ratio, hand_to_elbow_ratio) while the body is refined.
  int arm_min_frames = 1;

  // Hips: the paper's thigh extremum pulled towards the hip joint on the
  // pelvis frame (CMU proportions) by this weight.
  double hip_prior_weight = 1.0;       // 0 = the paper
  double hip_drop_ratio = 0.065;       // prior: hips this far below the pelvis along D_t2d
  double hip_half_width_ratio = 0.06;  // prior: and this far to either side along D_l2r
  // Measure how far the hips lie ahead of the torso's axis (along D_b2f)
  // over the refine frames, and move the hips' prior by it (off: on the
  // axis). Per frame, on each upright thigh (within hip_forward_max_tilt of
  // D_t2d): the line from the knee through the centroid of the thigh's
  // voxels in a slab hip_forward_slab_ratio deep from hip_forward_gap_ratio
  // below the measured crotch (/ L_stat), at the thigh's length. The
  // median of at least 8 such samples (fewer: 0), at most
  // hip_forward_max_ratio (/ L_stat) either way.
  bool measure_hip_forward = true;
  double hip_forward_max_tilt = 0.25;  // rad
  double hip_forward_gap_ratio = 0.01;
  double hip_forward_slab_ratio = 0.06;
  double hip_forward_max_ratio = 0.03;
  // Measure the crotch (the top of the gap between the legs, below the torso
  // axis) over the refine frames and place the pelvis and the hips' prior
  // from it, instead of from B by pelvis_ratio and hip_drop_ratio; and the
  // thigh length from the hips' prior to the knees.
  bool measure_crotch = true;
  double pelvis_above_crotch_ratio = 0.095;  // / L_stat
  double hip_above_crotch_ratio = 0.07;      // / L_stat
  // The measured crotch at most this far below B (/ L_stat; 0 = no bound):
  // thighs whose gap the cameras do not carve (touching, or a performer
  // facing between two cameras) only lower it. The CMU skeletons' crotches
  // lie 0.36-0.46 L below B.
  double crotch_max_ratio = 0.46;
  // No crotch seen over the refine frames (legs together, or a performer
  // facing between two of four cameras: seen at 45 degrees the near thigh
  // hides the gap and the hull's cones fill it): the crotch this far below
  // B (/ L_stat; the studio's skeletons' lie 0.36-0.46 L below it) once the
  // refine frames are over, the pelvis and the hips' prior placed from it
  // as from a measured one, the legs measured and split below it (0 = off:
  // the pelvis by pelvis_ratio, the fixed leg ratios, no split).
  double crotch_prior_ratio = 0.415;
  bool measure_thigh = false;  // thigh length: median hips' prior to knee, refine frames
  // Leg length (hip to ankle, thigh + calf) from the hips' prior to the
  // sole-anchored ankles over the refine frames: this quantile of the
  // distances (a straight leg reaches farthest; bent knees shorten it).
  // The split keeps thigh_ratio : calf_ratio. 0 = off (the fixed ratios).
  double leg_length_quantile = 0.8;

  // Initialisation: the head sphere must be at least this full of hull
  // voxels (fraction of its volume; hull input only), which tells the face
  // from a hand raised above the head.
  double min_head_fill = 0.5;
  // At initialisation, the face among the skin components whose top lies
  // within this of the highest (/ L_stat): the largest (a hand raised
  // beside the head is as high as the face, and shows less skin than a
  // face and its neck). 0 = the top-most (paper).
  double init_face_margin = 0.05;

  // Iterative fits.
  // D_b2f from the normal of the face shell (least-inertia axis of the face
  // skin voxels, signed by the paper's centroid direction) rather than from
  // the centroid direction alone.
  bool face_normal = true;
  // ... unless that normal lies within this of the head axis (rad; a face
  // looking down at the floor: its normal's part across the axis is noise;
  // 0 = always the normal).
  double face_normal_min_tilt = 0.5;
  // ... and once it did, until the normal lies this far from the axis (rad;
  // a face looking down wavers across face_normal_min_tilt from frame to
  // frame, and the normal's direction on the frames just outside it is still
  // noise). Not less than face_normal_min_tilt.
  double face_normal_exit_tilt = 0.8;
  // A face showing fewer skin voxels than this share of the last frames'
  // (a face half hidden or turning away: its small shell's normal and its
  // centroid both swing) holds the heading; the reference is the last
  // frame's face, or the one before it times face_normal_share_decay when
  // that is larger, so a face that stays small is the reference within a
  // few frames. 0 = off.
  double face_normal_min_share = 0.6;
  double face_normal_share_decay = 0.85;
  // While tracking, the face shell's normal takes its sign from the face
  // centroid's side of the head centre when that lies farther than this
  // (head radii) along it, else from the previous direction (which a fast
  // turn leaves stale). 0 = always the previous direction.
  double face_sign_margin = 0.2;
  // D_b2f from the torso's depth axis (its voxels' least spread across the
  // torso axis) when the torso set is at least this much wider than deep
  // (ratio of variances); the face direction gives its sign.
  bool torso_depth_axis = true;
  double torso_anisotropy = 1.2;
  // D_l2r from the chest's widths as the cameras see them (TrackerInput::
  // cameras; off when none are given). The hull's section across the torso
  // axis (a slab from width_slab_top_ratio to width_slab_bottom_ratio *
  // L_stat below B, head removed) spans across each camera's line of sight
  // what that camera's silhouette does; an elliptic section of depth / width
  // torso_section_ratio spans w(psi)^2 = C (1 + k cos 2 (psi - theta)) along
  // direction psi, theta its left-right axis (section_axes). Seen by cameras
  // 90 degrees apart the hull's section is near a rectangle whatever the
  // heading, so the voxels' spread snaps D_b2f to the cameras; the widths
  // do not, but two view directions leave two mirror solutions about them,
  // and arms held before the chest deepen it. So the fitted axis is taken
  // only:
  // - where the spread is weak (its variance ratio under torso_anisotropy;
  //   width_weak_only; false = always);
  // - for the candidate nearest the previous frame's axis (the face's at
  //   initialisation), within width_max_turn (rad; 0 = any turn);
  // - when the next candidate (the mirror) is farther by at least
  //   width_mirror_margin (rad);
  // - at least width_min_off (rad) from every camera's line of sight and
  //   its perpendicular, where the widths barely change with theta.
  // Candidates: the residual's local minima within width_near_best of its
  // range above the best.
  bool torso_width_heading = true;
  double torso_section_ratio = 0.7;
  double width_slab_top_ratio = 0.12;
  double width_slab_bottom_ratio = 0.25;
  double width_min_off = 0.17;
  bool width_weak_only = true;
  double width_max_turn = 0.35;
  double width_mirror_margin = 0.1;
  double width_near_best = 0.3;
  // - and, of several candidates, only the one nearest the torso voxels'
  //   own widest spread across the axis (weak as it is there: a candidate
  //   nearer the reference but not the spread is the mirror).
  bool width_spread_check = true;
  // A heading left behind by a turn faster than width_max_turn (arms
  // raised: the face and the weak spread lag) has the widths' candidates
  // refused frame after frame. When the candidate the torso's spread picks
  // of a mirror pair (nearer it than the mirror by width_mirror_margin) is
  // the same line, within width_recover_step (rad) frame to frame, on
  // width_recover_frames frames in a row, it is taken however far it lies
  // from the previous heading (0 = never).
  int width_recover_frames = 3;
  double width_recover_step = 0.15;
  // rad: D_b2f turning more than this between frames is a wrong sign or a
  // bad fit (a body turns at most a few degrees per frame): the turned-back
  // direction is taken if it is within the step, else the previous one.
  double facing_max_step = 0.7;
  // A fit held back by that step on the frame before and again now, within
  // a step of the last held-back fit, is taken (sign from the face centroid
  // as in face_sign_margin, else from that fit): a fast
  // turn (a spin) outruns the held direction, and holding it would keep
  // the facing and the hands' sides stale for the rest of the turn.
  bool facing_recover = true;
  // ... with the sign, when the face does not tell it, of the smaller turn
  // from the held direction rather than that of the last held fit (whose
  // sign was read from the stale direction, across the right angle when
  // the turn nears it: held-out mb/05_06's spin).
  bool recover_sign_from_held = true;
  // ... but not a fit within recover_perp (rad) of a right angle to the held
  // direction while the torso's spread is weak (its variance ratio under
  // torso_anisotropy): a near-square section's depth and width axes swap,
  // two frames in a row, without the body turning (0 = take those too).
  double recover_perp = 0.35;
  double epsilon_head = 0.001;  // m: head sphere centre step that ends the fit
  // rad: a head axis turning more than this from the previous frame's (from
  // the vertical at initialisation) is noise; the previous one is kept.
  double head_axis_max_step = 0.5;
  // Head axis from the neck: the direction from the centroid of the hull's
  // neck slab (the voxels just below the head sphere, within
  // neck_radius_ratio * L_stat of the axis, neck_slab_ratio * L_stat thick)
  // to the head centre, instead of the head set's principal axis (a head
  // that is about as deep as it is tall has no reliable principal axis).
  bool head_axis_from_neck = true;
  double neck_slab_ratio = 0.03;
  double neck_radius_ratio = 0.045;
  // Head top from the hull: the top of the head set along its axis less this
  // (the joint under the scalp), / L_stat; < 0 = C + head_joint_ratio along the axis.
  double head_top_below_hull_ratio = 0.015;
  // The neck joint as far below the head centre as the crown lies above it
  // (the median over the refine frames), less this (/ L_stat; < 0 = at B,
  // C - head_joint_ratio along the axis, as before the median has 8 frames).
  // B itself, the torso's anchor, stays there.
  double neck_crown_margin_ratio = 0.02;
  int head_max_iterations = 20;
  double epsilon_torso = 0.002;  // m: lower cap step (and axis-to-centroid distance) that ends it
  int torso_max_iterations = 20;

  // Sets and components.
  int min_skin_component = 2;    // voxels: smaller skin components are noise, at any grid
  double min_skin_area = 10e-4;  // m^2: and those of fewer voxels than this area in voxel faces
                                 // (4 voxels at 128^3 of the default volume, 2 at 64^3)
  int min_component = 8;         // voxels: smaller shape components are noise
  // fraction: a hand farther than this times (L_arm + hand-to-elbow) plus
  // 5 cm from a shoulder's anthropometric place cannot be that side's hand.
  // The sides swap only on a gross violation (10 cm beyond) that the other
  // side resolves: the shoulder places lean on D_l2r, itself an estimate.
  double reach_slack = 1.2;
  // / L_stat: both hands farther than this across the midline (along D_l2r
  // from B), each on the other's side, are swapped. 0 = off (the default
  // since the twenty-first round: arms crossed before the chest put each
  // hand 0.15-0.2 L on the other's side, daz/05_14; the elbow circles' side
  // check and the reach test above catch the lost assignments this guarded).
  double cross_ratio = 0;
  double join_distance = 0.12;  // m: both previous hands this close to one blob = joined hands
  // A warm initialisation's one skin blob beyond the reach of one shoulder
  // (reach_slack) is the other side's hand, not both hands joined; the hand
  // not seen hangs from its shoulder, carried (max_carry_frames) until seen.
  // false = both.
  bool init_one_hand_side = true;
  // Two hands' sides by continuity compare them with the previous hands
  // moved on by this fraction of their last frame's motion (0 = the
  // previous hands).
  double hand_prediction = 0.5;
  double leg_max_distance = 0.3;  // m: voxels farther from every leg segment are not legs
  // The previous leg segments are moved on by this fraction of their last
  // frame's motion before the point-to-line mapping (a swinging leg moves
  // 5-15 cm a frame and crosses the other; 0 = the paper's previous segments).
  double leg_prediction = 0.5;
  // Below the measured crotch, two leg components whose upper thighs do not
  // tell their sides each go to the leg whose segments are nearer most of
  // their voxels (false: such frames fall back to voxel-by-voxel mapping).
  bool legs_split_vote = true;
  // Once the legs split below the crotch into their two components, a voxel
  // below it in neither (a ghost of the visual hull: two legs in a stride,
  // seen from the room's corners, leave phantom volumes where their
  // silhouette cones cross; or a piece of a leg) counts for the leg segment
  // it lies within this distance of (m), and for no leg beyond it. 0 = off:
  // such voxels are mapped as any other, within leg_max_distance.
  double leg_stray_radius = 0.08;
  // A knee farther than this times the thigh from its hip's prior (the
  // pelvis frame's place) cannot hang from that hip: the legs were lost
  // (one mapped onto the other in a stride) and are found again on this
  // frame from the two foot components, as at initialisation. 0 = off.
  double leg_reset_ratio = 1.5;
  // Beyond the paper: a foot whose ankle moved less than foot_still_step
  // (m a frame, across the floor) on foot_plant_frames frames in a row is
  // planted there, unless it stands higher than the other foot by more
  // than foot_plant_rise. While the legs are not split at the crotch, the voxel
  // component near the floor (below feet_height_ratio L) about a planted
  // ankle (within foot_plant_radius across the floor) is all that foot's,
  // and the other large one the other foot's: a swinging foot passing a
  // stance foot then cannot take it. A component that also reaches the
  // other ankle's last place, or has grown by half since the plant was
  // first held, holds both feet (split as below, or left to the mapping). The plant is
  // dropped once no such component is there (the foot lifted) or the ankle
  // is more than 2 foot_plant_radius from it. 0 = off.
  int foot_plant_frames = 3;
  double foot_still_step = 0.03;
  double foot_plant_radius = 0.06;
  double foot_plant_rise = 0.03;  // m: a foot this much higher than the other is not planted
  // ... and a component holding both feet while only one is planted (the
  // swinging foot passing the stance foot in a stride) is split by the
  // plant's footprint instead: the floor columns its component covered when
  // the plant was first held (a planted foot does not move) are the planted
  // foot's, one voxel about them too, and the rest of it is the other
  // foot's, unless that rest is under foot_plant_footprint_rest of the
  // plant's component (a fraction): then the other foot is another
  // component, or hidden in the footprint when there is none (no say). Not
  // when the other ankle was above the floor slab (a foot raised over the
  // stance foot). false = such a component is left to the mapping.
  bool foot_plant_footprint = true;
  double foot_plant_footprint_rest = 0.125;

  // Loss of track and re-initialisation.
  int min_voxels = 200;  // fewer carved voxels: nobody there (state lost / init)
  // m^2: more hull on the box's side and top faces (voxel faces) is a person
  // leaving it; a hand or a foot reaching out of the box is not
  // (0.07 m^2 = about 290 voxels at 128^3 of the default volume, 72 at 64^3).
  double max_edge_area = 0.07;
  double max_face_jump = 0.3;    // m: the face moving farther between frames is a loss
  double bone_tolerance = 0.35;  // fraction: a torso / head bone off by more is a loss
  // A second hull component at least this fraction of the largest's voxels,
  // and at least min_stature tall, is a second person: the frame is not
  // tracked ("two people in the volume"). 0 = off.
  double second_body_ratio = 0.25;
  double min_stature = 1.0;   // m: shorter L_stat at init is not a standing person
  double max_stature = 2.3;   // m
  int max_carry_frames = 15;  // frames a hidden hand / leg keeps its last estimate as tracked
  // A hidden hand (and its elbow) moves with the torso frame while carried
  // (the rigid motion of B and D_b2f, D_l2r, D_t2d since the last frame);
  // false = kept where it was last seen.
  bool carry_hands_with_torso = true;
  int refine_frames = 30;  // frames after init over which L_stat is averaged
  // Beyond the paper: after a loss, a person about as tall as the body
  // measured over a whole refine period (see below) is taken to be that
  // person again: the measured body is kept, and the initialisation takes
  // touching forearms (each hand's side of the plane between the hands;
  // sides still from D_l2r) and joined hands (one blob, its forearms split
  // by the plane across D_l2r), which the paper's two distinct forearms
  // would refuse for as long as the hands stay near each other (a dance
  // hold).
  bool warm_reinit = true;
  // "About as tall": at most warm_reinit_below shorter and warm_reinit_above
  // taller than the measured stature (fractions of it). Taller by more than
  // 5 % is common: the stature is a mean over the refine frames, and a
  // performer who bobs up in a skip or a run measures over it (daz/05_14
  // enters mid-stride, its head at 1.62 m, 1.65 in the hull, against 1.56
  // measured); shorter is a pose bent out of the initialisation's (coming
  // out of a cartwheel: mb/05_06).
  double warm_reinit_below = 0.05;
  double warm_reinit_above = 0.08;
  // ... or, after a loss of this track, up to warm_reinit_upright_below
  // shorter (a fraction of the measured stature) when the initialisation
  // finds the torso within warm_reinit_upright_tilt of vertical: a kneel or
  // a lunge (max/131_01 kneels on one knee, its head at 0.56-0.75 of its
  // height), not a body bent over (coming out of a cartwheel, mb/05_06: its
  // torso 30-60 deg from vertical at 0.75-0.95 of its height). Not before
  // the first track (a shorter person than a body given beforehand is
  // someone else), nor once the volume has been empty or reinit_wait_frames
  // have passed since the loss (as for crouching below). 0 = off.
  double warm_reinit_upright_below = 0.3;
  double warm_reinit_upright_tilt = 0.3;  // rad
  // ... and after a loss, a person shorter than reinit_height_ratio of that
  // body's height is taken to be that person crouching, not a shorter one:
  // no cold initialisation (which would measure a new, short body and keep
  // it when they stand up) until they stand, the volume has been empty (a
  // new person may come in), or reinit_wait_frames frames have passed since
  // the loss. Not before the first track (a body given beforehand may be
  // someone else's). 0 = off.
  double reinit_height_ratio = 0.95;
  int reinit_wait_frames = 90;
  // ... and, at such an initialisation (the body known: measured before,
  // or given), with one foot off the floor (a leg raised, a hop) the feet
  // from the legs' two components below the measured crotch, either side
  // of the midline, instead of two foot components below
  // feet_height_ratio: the foot at each component's far end from the
  // pelvis cap. A first (cold) initialisation still needs both feet down.
  bool warm_init_leg_components = true;
  // ... each component reaching at least this share of the leg's length
  // (thigh + calf) from the pelvis cap: a leg about straight.
  double warm_init_leg_reach = 0.7;
  // ... or, one leg about straight, the other folded (a thigh raised, its
  // calf tucked under: a passe, an attitude): the folded leg's knee and
  // foot from a search over its component's voxels (knee at L_thigh from
  // the hip's prior, foot at L_calf from the knee) for the two segments
  // nearest its voxels, kept if their mean distance (each voxel's to the
  // nearer segment, capped at 0.1 L_stat) is at most this / L_stat
  // (0 = off: both legs must reach).
  double warm_init_folded_fit = 0.05;
  // While tracking, a leg folded the same way (its component below the
  // crotch reaching less than warm_init_leg_reach of the leg from the
  // pelvis cap, the other leg's reaching more) takes its knee and foot
  // from the same search when it fits within warm_init_folded_fit: point-
  // to-line mapping loses a folded leg swung round (a rond de jambe, a
  // kick with the knee turned out).
  bool folded_leg_fit = true;
  // ... and, no leg placed so, the leg whose usual fit puts its hip more
  // than this / L_stat from the pelvis frame's hip (0 = off) takes the same
  // search over all the legs' voxels, the other leg about straight: a
  // folded leg's foot touching the standing leg leaves one component below
  // the crotch, and the calf set's axis then runs along the raised thigh.
  double folded_leg_hip_shift = 0.065;

  bool filter = false;  // One-Euro smoothing of the output joints (off for evaluation)
  OneEuroOptions one_euro{};
  double fps = 30;  // frames per second of the input (for the filter)

  // Throws hullcap::Error naming the first invalid field.
  void check() const;
};

// One frame's voxel sets; trivially built from ReconstructionSets
// (actors/visibility): {sets.grid, &sets.hull, sets.visible, sets.skin}.
struct TrackerInput {
  GridSpec grid;
  const Occupancy* hull = nullptr;         // all carved voxels; null = use visible only
  std::span<const std::uint32_t> visible;  // visible surface voxels, sorted ids
  std::span<const std::uint32_t> skin;     // skin voxels (subset of visible), sorted ids
  int frame = 0;
  std::span<const Eigen::Vector3d> cameras;  // camera centres, world (torso_width_heading)
};

// The left-right axis of an elliptic section (depth / width depth_ratio)
// from its widths along directions psi (rad, in the section's plane): the
// angles theta in [0, pi) whose model w(psi)^2 / 4 = C (1 + k cos 2 (psi -
// theta)), k = (1 - r^2) / (1 + r^2), fits the widths best (the local
// minima of the residual within near_best of its range above the best).
// Widths along two directions leave two mirror-image solutions about them.
void section_axes(std::span<const double> psi, std::span<const double> widths, double depth_ratio,
                  double near_best, std::vector<double>& out);

// Of section_axes' candidate axes (angles in the section's plane, lines:
// modulo pi), the one nearest a reference axis at angle ref: only within
// max_turn of it (rad; 0 = any), only if the next candidate is farther from
// it by mirror_margin (rad), and, given spread (the angle of the torso
// voxels' widest spread), only if it is also the candidate nearest that.
// False when none is taken.
// Of the axes (lines, radians), the one nearest `spread` when it is nearer
// than every other by at least mirror_margin; false if there are fewer than two.
bool pick_by_spread(std::span<const double> axes, double spread, double mirror_margin, double* out);
bool pick_section_axis(std::span<const double> axes, double ref, std::optional<double> spread,
                       double max_turn, double mirror_margin, double* out);

enum class HandsCase { kNone, kTwoDistinct, kTwoColliding, kJoined, kOne };
std::string_view to_string(HandsCase c);

// Body dimensions in use (metres), from L_stat at initialisation.
struct Anthropometry {
  double stature = 0;  // L_stat
  double head_radius = 0;
  double torso_length = 0;
  double torso_radius = 0;
  double forearm = 0;
  double arm = 0;
  double thigh = 0;
  double calf = 0;
  double reach = 0;
  double shoulder_half_width = 0;  // shoulder joint to the torso axis, along D_l2r
  double shoulder_drop = 0;        // B to the shoulder joints along D_t2d
  double hand_to_elbow = 0;        // hand centre to elbow
  double pelvis_drop = 0;          // B to the pelvis along D_t2d
  double hip_drop = 0;             // B to the hips' prior along D_t2d
  double hip_forward = 0;          // the hips' prior ahead of the torso axis along D_b2f (signed)
  double crotch_drop = 0;          // B to the crotch along D_t2d (0 = not measured)
  double foot_reach = 0;           // a flat foot's reach from the shank's axis (0 = not measured)
  double neck_drop = 0;  // head centre to the neck joint along the head axis (0 = not measured)
};

struct PoseResult {
  int frame = 0;
  TrackState state = TrackState::kInit;
  bool has_joints = false;          // false until the first initialisation
  Joints15 joints = zero_joints();  // DESIGN order, world metres, z up
  std::array<bool, kNumJoints> tracked{};
  // Diagnostics.
  HandsCase hands = HandsCase::kNone;
  int head_iterations = 0;
  int torso_iterations = 0;
  int active_voxels = 0;
  bool legs_split = false;      // the legs came from their two components below the crotch
  bool legs_reset = false;      // the legs were found again from the feet (leg_reset_ratio)
  int legs_folded = 0;          // legs placed by the folded-leg search (folded_leg_fit)
  bool feet_planted = false;    // floor components went to planted feet (foot_plant_frames)
  bool feet_footprint = false;  // ... one holding both split by a plant's footprint
  bool warm_init = false;       // initialised again with the measured body (warm_reinit)
  bool arm_swap = false;        // the hands' sides were swapped by the arms' hull evidence
  bool width_heading = false;   // D_b2f from the chest's widths (torso_width_heading)
  bool face_centroid = false;   // the face's D_b2f from its centroid: its shell faces along the
                                // head axis (face_normal_min_tilt)
  // The torso set's width / depth variance ratio across its axis (D_b2f from
  // its depth axis when over torso_anisotropy), and D_b2f as the head gave it.
  double torso_spread = 0;
  Eigen::Vector3d face_b2f = Eigen::Vector3d::Zero();
  int facing_fix = 0;       // D_b2f turned too far: 1 = sign turned back, 2 = previous kept,
                            // 3 = taken (two fits in a row agree: facing_recover)
  const char* reason = "";  // why the frame is init / lost (static string)
  Anthropometry body{};
  // Refine frames the body has been measured over in this track (options'
  // refine_frames once it is final, or from the start when it was known).
  int body_frames = 0;
  // The body's measurement is over: its refine frames, and the wait for hung
  // arms' shoulder widths (shoulder_hung_wait_frames) if they left it open.
  bool body_final = false;
  Eigen::Vector3d back_to_front = Eigen::Vector3d::Zero();  // D_b2f
  Eigen::Vector3d left_to_right = Eigen::Vector3d::Zero();  // D_l2r (towards the subject's right)
};

class Tracker {
 public:
  explicit Tracker(const TrackerOptions& options = {});
  // Processes the next frame. Never throws on bad data (empty sets, a person
  // leaving the volume): the state and reason say what happened.
  PoseResult update(const TrackerInput& input);
  // Forgets the track: the next frame initialises again.
  void reset();
  // Allocates the scratch for frames on grid now (start-up), so that the
  // first frame does not pay for it; optional, update() allocates if needed.
  void reserve(const GridSpec& grid);
  // Starts tracks with this body (measured by an earlier pass over the same
  // take) instead of measuring one over their refine frames: an
  // initialisation whose height is within 5 % of the body's takes it as it
  // is, as a warm re-initialisation does; any other measures its own.
  void set_known_body(const Anthropometry& body);
  [[nodiscard]] const TrackerOptions& options() const { return options_; }

 private:
  struct Face {
    std::vector<Point3f> points;
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  };
  struct Pose {
    Joints15 j = zero_joints();
    Eigen::Vector3d head_centre = Eigen::Vector3d::Zero();
    Eigen::Vector3d head_axis = Eigen::Vector3d::UnitZ();
    Eigen::Vector3d b2f = Eigen::Vector3d::UnitX();
    Eigen::Vector3d l2r = -Eigen::Vector3d::UnitY();
    Eigen::Vector3d t2d = -Eigen::Vector3d::UnitZ();
    Eigen::Vector3d b = Eigen::Vector3d::Zero();  // paper's B (before the neck offset)
    Eigen::Vector3d p = Eigen::Vector3d::Zero();  // lower cap centre of the torso cylinder
    std::array<int, kNumJoints> carried{};        // frames each joint has been carried over
    Eigen::Vector3d b2f_fit =
        Eigen::Vector3d::UnitX();  // the torso's D_b2f fit, before the step test
    int facing_held = 0;           // frames in a row whose fit the step test held back
    // The spread's pick of the widths' candidates (a left-right line) while
    // the width heading is refused, and on how many frames in a row.
    Eigen::Vector3d width_pending = Eigen::Vector3d::Zero();
    int width_pending_n = 0;
    Eigen::Vector3d face_offset = Eigen::Vector3d::Zero();  // face centroid - head centre
    bool face_centroid = false;  // D_b2f from the face's centroid (face_normal_min_tilt)
    double face_voxels = 0;      // the face's reference size, voxels (face_normal_min_share)
    // Planted feet (foot_plant_frames), left and right.
    std::array<Eigen::Vector3d, 2> plant{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
    std::array<bool, 2> planted{};
    std::array<int, 2> still{};       // frames in a row the ankle moved less than foot_still_step
    std::array<int, 2> plant_size{};  // voxels of the plant's floor component when first held
    // Its footprint (foot_plant_footprint): the floor columns (grid index
    // modulo nx ny) of that component and those next to them, sorted.
    std::array<std::vector<std::uint32_t>, 2> plant_cells;
  };

  bool load(const TrackerInput& in, PoseResult& out);
  bool estimate(bool init, PoseResult& out);
  bool fit_head(bool init, PoseResult& out);
  bool fit_torso(bool init, PoseResult& out);
  // D_l2r from the chest's widths across the cameras' lines of sight
  // (torso_width_heading); false when they do not place it.
  // spread: the torso voxels' widest direction across d (zero: none).
  bool width_heading(const Eigen::Vector3d& d, const Eigen::Vector3d& ref,
                     const Eigen::Vector3d& spread, Eigen::Vector3d* l2r);
  Eigen::Vector3d face_direction(const Eigen::Vector3d& face_c, const Eigen::Vector3d& head_c,
                                 const Eigen::Vector3d& axis, const Eigen::Vector3d& ref,
                                 bool* from_centroid) const;
  bool fit_hands(bool init, PoseResult& out);
  void fit_shoulders();
  [[nodiscard]] Eigen::Vector3d hip_prior(bool right) const;
  [[nodiscard]] bool legs_lost() const;
  // score_out: the best candidate's arm_score (limb voxels hit).
  Eigen::Vector3d elbow_on_circle(const Eigen::Vector3d& shoulder, const Eigen::Vector3d& hand,
                                  const Eigen::Vector3d& guess, const Eigen::Vector3d& lateral,
                                  int* score_out = nullptr, double upper = 0,
                                  double lower = 0) const;
  // at_prior (elbow_on_circle about the shoulder, whose score is base), or
  // the elbow on the circle about the shoulder moved along D_b2f by
  // elbow_shoulder_shift_ratio where that circle holds clearly more of the arm.
  Eigen::Vector3d elbow_on_shifted_circles(const Eigen::Vector3d& shoulder,
                                           const Eigen::Vector3d& hand,
                                           const Eigen::Vector3d& guess,
                                           const Eigen::Vector3d& lateral,
                                           const Eigen::Vector3d& at_prior, int base) const;
  [[nodiscard]] int arm_score(const Eigen::Vector3d& shoulder, const Eigen::Vector3d& elbow,
                              const Eigen::Vector3d& hand) const;
  [[nodiscard]] bool limb_voxel(const Eigen::Vector3d& p) const;
  void carry(Joint k, bool seen);
  bool fit_legs(bool init, PoseResult& out);
  bool split_legs_below_crotch(const Point3f (&seg)[4][2]);
  // The floor components about the planted feet go to those feet
  // (foot_plant_frames); true when any did, *by_footprint when one holding
  // both feet was split by a plant's footprint. Drops plants no component holds.
  bool split_feet_at_plants(bool* by_footprint);
  // Counts the feet's still frames and plants or drops them (end of fit_legs).
  void update_plants();
  // Active voxels farther than cut from B along D_t2d (positions in set_c_),
  // labelled into components (hand_comps_, returned).
  const Components& label_below(double cut);
  // Mean lateral offset (along D_l2r from B) of a label_below component's
  // voxels within a tenth of L_stat below the cut; false if too few.
  bool upper_thigh_lateral(std::span<const std::uint32_t> comp, double cut, double& lat) const;
  // A warm initialisation's feet from the legs' two components below the
  // crotch (warm_init_leg_components): [0] the right, [1] the left; false
  // unless there are two, either side of the midline. folded[i]: that leg's
  // knee[i] and foot[i] come from the folded-leg search
  // (warm_init_folded_fit); otherwise knee[i] is unset.
  bool feet_from_leg_components(Eigen::Vector3d (&foot)[2], Eigen::Vector3d (&knee)[2],
                                bool (&folded)[2]);
  // The folded-leg search over voxels (positions in pts_); false if no pair
  // of segments fits within warm_init_folded_fit. other: the other leg's
  // hip, knee and foot, whose bones also explain the voxels they are nearer.
  bool fit_folded_leg(std::span<const std::uint32_t> comp, bool right, Eigen::Vector3d& knee,
                      Eigen::Vector3d& foot, const Eigen::Vector3d* other = nullptr);
  // Whether any of the voxels (positions in pts_) lies within a voxel and
  // a half of one of the volume's side faces (x or y).
  bool at_side_face(std::span<const std::uint32_t> ids) const;
  // Whether most of a label_below component's voxels (positions in set_c_)
  // lie nearer the right leg's segments seg[2..3] than the left's seg[0..1].
  bool votes_right(std::span<const std::uint32_t> comp, const Point3f (&seg)[4][2]) const;
  // folded_leg_fit on this frame's legs; the number of legs it placed.
  int refit_folded_legs();
  // folded_leg_hip_shift on this frame's legs; whether it placed one.
  bool refit_displaced_leg();
  // A folded-leg search's knee and foot at the body's bone lengths.
  void place_folded_leg(bool right, const Eigen::Vector3d& knee, const Eigen::Vector3d& foot);
  bool bones_plausible() const;
  // The body at stature from the measurements so far; last: the refine
  // frames' final call (the crotch's prior waits for it).
  void set_body(double stature, bool last = false);
  [[nodiscard]] double shoulder_extent(double* hung = nullptr) const;
  static constexpr int kShoulderBins = 64;
  using ShoulderTops = std::array<float, 2 * kShoulderBins>;
  void shoulder_tops(ShoulderTops& out) const;
  [[nodiscard]] double crotch_extent() const;
  // The median (the upper one of an even count) of values, sorted partly in
  // tmp_widths_; values must not be empty.
  double median_of(const std::vector<double>& values);
  void finish(PoseResult& out);

  // Active-set helpers (positions into pts_).
  void gather_sphere(const Eigen::Vector3d& c, double r, std::vector<std::uint32_t>& out) const;
  void deactivate(std::span<const std::uint32_t> members);
  void component_containing(std::span<const std::uint32_t> members, const Eigen::Vector3d& p,
                            std::vector<std::uint32_t>& out);
  void forearm_set(const Eigen::Vector3d& hand, std::vector<std::uint32_t>& out);
  Eigen::Vector3d elbow_from(std::span<const std::uint32_t> farm,
                             const Eigen::Vector3d& hand) const;
  Inertia inertia_of(std::span<const std::uint32_t> members) const;
  Eigen::Vector3d centroid_of(std::span<const std::uint32_t> members) const;

  TrackerOptions options_;
  Anthropometry body_{};
  Anthropometry measured_body_{};  // body_ at the end of the last complete refine period
  bool have_measured_body_ = false;
  bool warm_init_ = false;        // this initialisation keeps measured_body_ (warm_reinit)
  std::vector<float> face_tops_;  // each skin component's top (init)
  int reinit_waited_ = 0;         // frames without a track since the last one (reinit_height_ratio)
  bool known_body_ = false;       // measured_body_ came from set_known_body()
  bool have_track_ = false;
  bool ever_tracked_ = false;
  int frames_since_init_ = 0;
  int shoulder_wait_ = 0;  // tracked frames left to wait for hung widths
  double crown_ = 0;       // the crown above the head centre along its axis, this frame (0 = none)
  double stature_sum_ = 0;
  std::vector<double> shoulder_widths_;       // shoulder_extent() over the refine frames
  std::vector<double> shoulder_widths_hung_;  // the same, sides whose hand hangs below
  std::vector<ShoulderTops> shoulder_tops_;   // shoulder_tops() over the refine frames
  std::vector<double> tmp_widths_;
  static constexpr std::array<double, 3> kArmUpper{0.17, 0.19, 0.21};
  static constexpr std::array<double, 5> kArmLower{0.12, 0.14, 0.16, 0.18, 0.20};
  // The arm pairs are scored about shoulders at each of these half widths
  // (/ L_stat): the half width is measured over the same refine frames, and
  // the pairs are read at the measured one once it is known.
  static constexpr std::array<double, 13> kArmWidths{0.05, 0.06, 0.07, 0.08, 0.09, 0.10, 0.11,
                                                     0.12, 0.13, 0.14, 0.15, 0.16, 0.17};
  std::array<std::array<long, kArmUpper.size() * kArmLower.size()>, kArmWidths.size()>
      arm_totals_{};
  int arm_frames_ = 0;
  std::vector<double> crotch_drops_;  // crotch_extent() over the refine frames
  std::vector<double> crowns_;        // crown_ over the refine frames (neck_crown_margin_ratio)
  std::vector<double> hip_forwards_;  // the thighs' hips ahead of the prior, refine frames
  // Knees in the torso frame (along D_t2d from B, outwards, forwards) over
  // the refine frames, for the thigh length from the hips' prior.
  std::vector<Eigen::Vector3d> knees_local_;
  std::vector<Eigen::Vector3d> feet_local_;    // ankles, the same frame, for the leg length
  std::vector<double> foot_reaches_;           // feet on upright shanks over the refine frames
  std::vector<Point3f> fold_pts_, fold_feet_;  // fit_folded_leg's scratch
  std::vector<float> fold_cap_;                // each scored voxel's cap on its cost
  std::vector<std::uint32_t> fold_ids_;        // the voxels handed to fit_folded_leg
  Occupancy fold_occ_;                         // fit_folded_leg's hull when the input has none
  const Occupancy* hull_ = nullptr;            // this update's input hull (use_hull), or null
  double labelled_cut_ = -1;  // label_below's cut while set_c_ and hand_comps_ hold its labels
  bool measuring_ = false;    // this frame is one of the refine frames
  Pose prev_{};
  Pose cur_{};
  Joints15 last_good_ = zero_joints();  // joints of the last tracked frame
  Joints15 prev2_j_ = zero_joints();    // joints of the frame before prev_, when tracked in a row
  bool have_prev2_ = false;
  Face face_{};
  Face new_face_{};
  std::vector<Point3f> new_face_all_;        // this frame's face skin voxels
  double stature_now_ = 0;                   // this frame's L_stat (m)
  std::size_t min_skin_voxels_ = 4;          // min_skin_component / min_skin_area on this grid
  int face_comp_ = -1;                       // the face's index in comps_ while hands are found
  HandsCase hands_case_ = HandsCase::kNone;  // this frame's, for fit_shoulders
  bool arm_swapped_ = false;
  std::array<double, kBones.size()> bone_ref_{};
  OneEuroFilter filter_;

  // Per-frame scratch, reused.
  GridSpec grid_{};
  // grid_'s voxel size, kept per frame.
  Eigen::Vector3d voxel_size_ = Eigen::Vector3d::Ones();
  std::vector<std::uint32_t> ids_;  // active-set source voxel ids
  std::vector<Point3f> pts_;        // their centres
  std::vector<std::uint8_t> active_;
  std::vector<Point3f> skin_pts_;
  std::vector<std::uint32_t> skin_ids_;
  ComponentLabeler labeler_;
  Components comps_;
  std::vector<std::uint32_t> tmp_ids_;
  std::vector<std::uint32_t> set_a_, set_b_, set_c_, set_d_, set_e_;
  std::vector<std::uint32_t> near_head_;  // active voxels about the head sphere (axis, crown)
  mutable std::vector<Point3f> tmp_pts_;
  std::vector<std::uint8_t> used_;
  Occupancy limb_occ_;  // hull voxels left after the head and torso fits (elbow search)
  bool have_limb_occ_ = false;
  std::vector<Eigen::Vector3d> cameras_;  // this frame's camera centres
  std::vector<double> axes_;              // section_axes' candidates
  std::vector<Point3f> slab_pts_;         // width_heading's chest slab
  std::vector<std::uint32_t> hand_skin_;  // skin positions of the hand candidates
  Components hand_comps_;
  // Scratch: the hands relabelled at an initialisation (init_min_skin_component).
  Components init_hands_;
  std::vector<std::uint32_t> init_skin_;  // positions into the skin set
  std::vector<std::uint32_t> init_ids_;
  std::vector<std::uint8_t> init_mark_;
  std::array<std::vector<std::uint32_t>, 4> leg_sets_;  // thigh_l, calf_l, thigh_r, calf_r
  // Per active position: 0 left leg, 1 right, -1 not known, kStrayBelowCrotch
  // below the crotch in neither leg's component (see leg_stray_radius).
  std::vector<std::int8_t> leg_side_;
  static constexpr std::int8_t kStrayBelowCrotch = 2;
};

}  // namespace hullcap
