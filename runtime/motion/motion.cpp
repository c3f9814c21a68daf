#include "runtime/motion/motion.hpp"

#include "runtime/core/error.hpp"
#include "runtime/motion/skeleton.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace hullcap {
namespace {

// BVH is y up with the rest pose facing +z and the subject's left on +x; ours
// is z up. Forward -> +x, left -> +y, up -> +z: a rotation (det +1), so
// handedness and the subject's left are kept.
Eigen::Matrix3d world_from_bvh_axes() {
  Eigen::Matrix3d a;
  a << 0, 0, 1,  //
      1, 0, 0,   //
      0, 1, 0;
  return a;
}

// Standing heights (metres) a detected unit must give to be believed.
constexpr double kNominalHeightM = 1.70;
constexpr double kMinPlausibleHeightM = 1.3;
constexpr double kMaxPlausibleHeightM = 2.2;
// Warm-up: the first part holds the standing pose, the rest blends into the clip.
constexpr double kWarmupHoldFraction = 0.4;
// Frames of one result at most (about 600 MB of poses): 9 hours at 30 fps.
constexpr int kMaxFrames = 1000000;

struct Unit {
  double metres;
  const char* name;
};
constexpr std::array<Unit, 5> kUnits = {{{1.0, "metre"},
                                         {0.01, "centimetre"},
                                         {0.001, "millimetre"},
                                         {0.0254, "inch"},
                                         {(1.0 / 0.45) * 2.54 / 100.0, "CMU ASF unit"}}};

Eigen::Vector3d point(const SkeletonMap& map, const BvhGlobalPose& g, BodyPointId id) {
  return body_point(map, g, id);
}

double lowest_foot(const SkeletonMap& map, const BvhGlobalPose& g) {
  double y = std::numeric_limits<double>::infinity();
  for (BodyPointId id :
       {BodyPointId::kAnkleL, BodyPointId::kAnkleR, BodyPointId::kToeL, BodyPointId::kToeR})
    y = std::min(y, point(map, g, id).y());
  return y;
}

// The largest change of any rotation channel from row r to row r + 1,
// degrees, wrapped to [0, 180] (Euler angles jump by 360 across +-180).
double row_step(const BvhClip& clip, int r) {
  const double* f0 = clip.row(r);
  const double* f1 = clip.row(r + 1);
  double step = 0;
  for (const BvhJoint& j : clip.joints)
    for (std::size_t c = 0; c < j.channels.size(); ++c)
      if (j.channels[c] >= Channel::kXrotation) {
        const auto k = static_cast<std::size_t>(j.first_channel) + c;
        const double d = std::fmod(std::abs(f1[k] - f0[k]), 360.0);
        step = std::max(step, std::min(d, 360.0 - d));
      }
  return step;
}

// A synthetic rest frame: the converter's frame 0 with a zero root rotation
// followed by a jump to the real first pose.
bool has_rest_frame(const BvhClip& clip) {
  if (clip.frames < 2 || clip.joints.empty()) return false;
  const BvhJoint& root = clip.joints.front();
  const double* f0 = clip.row(0);
  bool root_rotation_zero = false;
  for (std::size_t c = 0; c < root.channels.size(); ++c) {
    if (root.channels[c] < Channel::kXrotation) continue;
    root_rotation_zero = true;
    if (f0[static_cast<std::size_t>(root.first_channel) + c] != 0.0) return false;
  }
  if (!root_rotation_zero) return false;
  // Degrees in 1/120 s: no real motion does that on every joint at rest.
  return row_step(clip, 0) > 5.0;
}

// Rows a converter put before the motion: the rest frame (has_rest_frame),
// then the rows it blends out of it over (the Daz and Biovision conversions
// turn joints by 20-80 degrees a row at 120 Hz for 3-4 rows, then the
// motion goes on at a few): from there, each row whose step to the next is
// faster than kLeadInDegPerSecond, for at most kLeadInMaxSeconds. Without a
// rest frame, only a first row that jumps that fast (biovision/10_01's, 83
// degrees to row 1 at 30 Hz). The shared clips' first real rows move under
// 10 degrees a row at 120 Hz; the scan stops at the first such row (real
// motion can be as fast later: mb/06_08 reaches 10.5 at its seventh row).
constexpr double kLeadInDegPerSecond = 1200;
constexpr double kLeadInMaxSeconds = 0.25;

int lead_in_rows(const BvhClip& clip, double source_fps, bool rest_frame) {
  int r = rest_frame ? 1 : 0;
  const double limit = kLeadInDegPerSecond / source_fps;
  const int cap = std::min(clip.frames - 1, static_cast<int>(kLeadInMaxSeconds * source_fps));
  while (r < cap && row_step(clip, r) > limit) ++r;
  return r;
}

void interpolate(const BvhLocalPose& a, const BvhLocalPose& b, double w, BvhLocalPose& out) {
  const std::size_t n = a.rotation.size();
  out.rotation.resize(n);
  out.translation.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    out.rotation[i] = a.rotation[i].slerp(w, b.rotation[i]);
    out.translation[i] = (1 - w) * a.translation[i] + w * b.translation[i];
  }
}

// Local pose at fractional motion row u (slerp between neighbouring rows).
void sample(const BvhClip& clip, double u, BvhLocalPose& a, BvhLocalPose& b, BvhLocalPose& out) {
  const int last = clip.frames - 1;
  u = std::clamp(u, 0.0, static_cast<double>(last));
  const int i0 = std::min(static_cast<int>(std::floor(u)), last);
  const int i1 = std::min(i0 + 1, last);
  const double w = u - i0;
  bvh_local_pose(clip, i0, a);
  if (w < 1e-9 || i1 == i0) {
    out = a;
    return;
  }
  bvh_local_pose(clip, i1, b);
  interpolate(a, b, w, out);
}

// The standing pose the tracker initialises on (the paper's section 5:
// standing, hands below the head, feet apart): arms hanging about 22 degrees
// out from the body with the elbows a little bent (two distinct forearms),
// legs slightly apart, facing like the clip's first frame and standing on the
// clip's floor. `first` is the clip's first local pose.
BvhLocalPose warmup_pose(const BvhClip& clip, const SkeletonMap& map, const BvhLocalPose& first,
                         double floor_y) {
  const std::size_t n = clip.joints.size();
  BvhLocalPose rest_local;
  bvh_rest_pose(clip, rest_local);
  BvhGlobalPose rest;
  bvh_forward_kinematics(clip, rest_local, rest);
  BvhGlobalPose g0;
  bvh_forward_kinematics(clip, first, g0);

  // Heading from the hips of the first frame (left x up = forward in BVH axes).
  const Eigen::Vector3d left =
      point(map, g0, BodyPointId::kHipL) - point(map, g0, BodyPointId::kHipR);
  double yaw = 0;
  if (std::hypot(left.x(), left.z()) > 1e-9) yaw = std::atan2(-left.z(), left.x());
  const Eigen::Quaterniond heading(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()));

  // Desired bone directions in the heading frame (x left, y up, z forward).
  struct Bone {
    BodyPointId joint, child;
    Eigen::Vector3d dir;
  };
  const std::array<Bone, 8> bones = {{
      {BodyPointId::kShoulderL, BodyPointId::kElbowL, {0.40, -1, 0.05}},
      {BodyPointId::kShoulderR, BodyPointId::kElbowR, {-0.40, -1, 0.05}},
      {BodyPointId::kElbowL, BodyPointId::kWristL, {0.22, -1, 0.40}},
      {BodyPointId::kElbowR, BodyPointId::kWristR, {-0.22, -1, 0.40}},
      {BodyPointId::kHipL, BodyPointId::kKneeL, {0.10, -1, 0.02}},
      {BodyPointId::kHipR, BodyPointId::kKneeR, {-0.10, -1, 0.02}},
      {BodyPointId::kKneeL, BodyPointId::kAnkleL, {0.10, -1, -0.02}},
      {BodyPointId::kKneeR, BodyPointId::kAnkleR, {-0.10, -1, -0.02}},
  }};

  std::vector<Eigen::Quaterniond> global(n, heading);
  std::vector<int> override_bone(n, -1);
  for (std::size_t b = 0; b < bones.size(); ++b)
    override_bone[static_cast<std::size_t>(map.at(bones[b].joint).joint)] = static_cast<int>(b);
  const int ankle_l = map.at(BodyPointId::kAnkleL).joint;
  const int ankle_r = map.at(BodyPointId::kAnkleR).joint;

  BvhLocalPose out = first;
  for (std::size_t i = 0; i < n; ++i) {
    const int p = clip.joints[i].parent;
    const Eigen::Quaterniond parent =
        p < 0 ? Eigen::Quaterniond::Identity() : global[static_cast<std::size_t>(p)];
    if (override_bone[i] >= 0) {
      const Bone& bone = bones[static_cast<std::size_t>(override_bone[i])];
      const Eigen::Vector3d rest_dir =
          rest.position[static_cast<std::size_t>(map.at(bone.child).joint)] - rest.position[i];
      global[i] = rest_dir.norm() > 1e-12 ? heading * Eigen::Quaterniond::FromTwoVectors(
                                                          rest_dir, bone.dir.normalized())
                                          : parent;
    } else if (p < 0 || static_cast<int>(i) == ankle_l || static_cast<int>(i) == ankle_r) {
      global[i] = heading;  // upright root; feet flat as in the rest pose
    } else {
      global[i] = parent;
    }
    out.rotation[i] = (parent.conjugate() * global[i]).normalized();
  }
  // Stand on the clip's floor, where the first frame's root is.
  for (std::size_t i = 0; i < n; ++i) {
    if (clip.joints[i].parent >= 0) continue;
    out.translation[i].y() = 0;
  }
  BvhGlobalPose g;
  bvh_forward_kinematics(clip, out, g);
  const double lift = floor_y - lowest_foot(map, g);
  for (std::size_t i = 0; i < n; ++i)
    if (clip.joints[i].parent < 0) out.translation[i].y() += lift;
  return out;
}

double smoothstep(double t) {
  t = std::clamp(t, 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

bool inside(const BodyPose& b, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  for (const Eigen::Vector3d& p : b.joints)
    if ((p.array() < lo.array()).any() || (p.array() > hi.array()).any()) return false;
  return true;
}

nlohmann::json to_json(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

// A body pose in the file frame -> world: p -> scale * axes * p + translation.
BodyPose to_world(const BodyPose& raw, double scale, const Eigen::Matrix3d& axes,
                  const Eigen::Vector3d& translation) {
  const Eigen::Matrix3d m = scale * axes;
  auto w = [&](const Eigen::Vector3d& p) -> Eigen::Vector3d { return m * p + translation; };
  BodyPose b = raw;
  for (Eigen::Vector3d& p : b.joints) p = w(p);
  for (Eigen::Vector3d* p :
       {&b.toe_l, &b.toe_r, &b.wrist_l, &b.wrist_r, &b.finger_l, &b.finger_r, &b.chest})
    *p = w(*p);
  b.head_forward = (axes * raw.head_forward).normalized();
  return b;
}

}  // namespace

void MotionOptions::check() const {
  auto bad = [](const std::string& what) { throw Error("motion options: " + what); };
  if (!(std::isfinite(fps) && fps > 0 && fps <= 1000))
    bad(fmt::format("fps = {} (expected frames per second in (0, 1000])", fps));
  if (!(std::isfinite(start_s) && start_s >= 0))
    bad(fmt::format("start_s = {} (expected seconds >= 0)", start_s));
  if (frames < -1) bad(fmt::format("frames = {} (expected -1 for all, or a count >= 0)", frames));
  if (!(std::isfinite(scale) && scale >= 0))
    bad(fmt::format("scale = {} (expected metres per BVH unit > 0, or 0 to detect)", scale));
  if (!(std::isfinite(height_m) && (height_m == 0 || (height_m >= 0.3 && height_m <= 3.0))))
    bad(fmt::format("height_m = {} (expected a standing height in [0.3, 3] m, or 0)", height_m));
  if (!(std::isfinite(warmup_s) && warmup_s >= 0 && warmup_s <= 600))
    bad(fmt::format("warmup_s = {} (expected seconds in [0, 600])", warmup_s));
  if (!volume_min.allFinite() || !volume_max.allFinite() ||
      (volume_max.array() <= volume_min.array()).any())
    bad("volume_min / volume_max (expected finite corners with max > min on every axis)");
}

std::filesystem::path default_motion_path() {
  return std::filesystem::path(HULLCAP_DATA_DIR) / "motion" / "06_14.bvh";
}

Joints15 truth_from_body(const BodyPose& body) { return body.joints; }

MotionClip motion_from_bvh(const BvhClip& clip, const MotionOptions& opts) {
  opts.check();
  HULLCAP_CHECK(clip.frames > 0 && !clip.joints.empty(), "clip '{}' is empty", clip.file);
  const SkeletonMap map = map_skeleton(clip);
  const Eigen::Matrix3d axes = world_from_bvh_axes();

  // Standing height of the rest pose, in file units.
  BvhLocalPose rest_local;
  bvh_rest_pose(clip, rest_local);
  BvhGlobalPose rest;
  bvh_forward_kinematics(clip, rest_local, rest);
  const double rest_height = point(map, rest, BodyPointId::kHeadTop).y() - lowest_foot(map, rest);
  if (!(rest_height > 0) || !std::isfinite(rest_height))
    throw Error(
        fmt::format("{}: the rest pose's head top is not above its feet (height {} "
                    "units): cannot scale it",
                    clip.file, rest_height));

  double scale = 0;
  std::string scale_source;
  if (opts.height_m > 0) {
    scale = opts.height_m / rest_height;
    scale_source = fmt::format("height_m: rest-pose standing height {:.6g} units -> {} m",
                               rest_height, opts.height_m);
  } else if (opts.scale > 0) {
    scale = opts.scale;
    scale_source = "given (scale option)";
  } else if (map.unit_m > 0) {
    scale = map.unit_m;
    scale_source = fmt::format("{} dialect: CMU ASF unit = (1/0.45) inch", map.dialect);
  } else {
    const Unit* best = nullptr;
    for (const Unit& u : kUnits)
      if (best == nullptr || std::abs(std::log(u.metres * rest_height / kNominalHeightM)) <
                                 std::abs(std::log(best->metres * rest_height / kNominalHeightM)))
        best = &u;
    const double h = best->metres * rest_height;
    if (h >= kMinPlausibleHeightM && h <= kMaxPlausibleHeightM) {
      scale = best->metres;
      scale_source = fmt::format(
          "detected: unit = 1 {} (rest-pose standing height {:.6g} units "
          "= {:.3f} m)",
          best->name, rest_height, h);
    } else {
      scale = kNominalHeightM / rest_height;
      scale_source = fmt::format(
          "detected: no common unit gives a plausible height for {:.6g} "
          "units; scaled to a nominal {} m",
          rest_height, kNominalHeightM);
    }
  }

  // Time range. Files print the frame time rounded (CMU: .0083333 for
  // 120 Hz): a rate that close to a whole number of frames per second is
  // taken as exact, so that 120 -> 30 fps takes every fourth row.
  if (!(clip.frame_time >= 1e-6 && clip.frame_time <= 1e4))
    throw Error(
        fmt::format("{}: Frame Time {} s is not a usable frame interval (expected 1e-6 "
                    "to 1e4 s)",
                    clip.file, clip.frame_time));
  double source_fps = 1.0 / clip.frame_time;
  if (std::abs(source_fps - std::round(source_fps)) < 1e-4 * source_fps && source_fps >= 0.5)
    source_fps = std::round(source_fps);
  const bool drop_rest = opts.skip_rest_frame && has_rest_frame(clip);
  const int first_row = opts.skip_rest_frame ? lead_in_rows(clip, source_fps, drop_rest) : 0;
  const int last_row = clip.frames - 1;
  const double clip_len_s = (last_row - first_row) / source_fps;
  const double first_u = first_row + opts.start_s * source_fps;
  if (first_u > last_row + 1e-9)
    throw Error(fmt::format("{}: start_s = {} s is past the end of the clip ({:.3f} s long)",
                            clip.file, opts.start_s, clip_len_s));
  const double step = source_fps / opts.fps;  // motion rows per output frame
  const double available_d = std::floor((last_row - first_u) / step + 1e-9) + 1;
  const double warm_d = std::round(opts.warmup_s * opts.fps);
  const double total_d = opts.frames >= 0 ? opts.frames : warm_d + available_d;
  if (total_d > kMaxFrames)
    throw Error(
        fmt::format("{}: the result would have {:.0f} frames, more than {}: choose fewer "
                    "frames or a lower fps",
                    clip.file, total_d, kMaxFrames));
  const int available = static_cast<int>(available_d);
  const int n_warm = static_cast<int>(warm_d);
  int n_clip = available;
  int n_total = n_warm + available;
  if (opts.frames >= 0) {
    n_total = opts.frames;
    n_clip = std::max(0, opts.frames - n_warm);
    if (n_clip > available)
      throw Error(
          fmt::format("{}: frames = {} ({} warm-up + {} of the clip) but the clip has only "
                      "{} frames at {} fps from start_s = {} s",
                      clip.file, opts.frames, n_warm, n_clip, available, opts.fps, opts.start_s));
  }

  // Sample the clip (at least its first frame: the warm-up blends into it),
  // keeping the body points in the file frame until the transform is known.
  const int n_sampled = std::max(n_clip, 1);
  std::vector<BodyPose> raw;
  raw.reserve(static_cast<std::size_t>(n_sampled));
  const Eigen::Matrix3d identity = Eigen::Matrix3d::Identity();
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
  BvhLocalPose a, b, local, first_local;
  BvhGlobalPose g;
  // Centre: mean horizontal pelvis over the frames used; floor: lowest foot point.
  Eigen::Vector3d centre(0, 0, 0);
  double floor_y = std::numeric_limits<double>::infinity();
  for (int k = 0; k < n_sampled; ++k) {
    sample(clip, first_u + k * step, a, b, local);
    if (k == 0) first_local = local;
    bvh_forward_kinematics(clip, local, g);
    raw.push_back(body_from_pose(map, g, 1.0, identity, zero));
    centre += point(map, g, BodyPointId::kPelvis);
    floor_y = std::min(floor_y, lowest_foot(map, g));
  }
  centre /= n_sampled;
  centre.y() = floor_y;
  if (!centre.allFinite())
    throw Error(
        fmt::format("{}: the motion goes to non-finite positions (values too large?)", clip.file));
  const Eigen::Vector3d translation = -scale * (axes * centre);

  MotionClip out;
  out.fps = opts.fps;
  out.source = clip.file;
  out.dialect = map.dialect;
  out.height_m = rest_height * scale;
  out.warmup_frames = std::min(n_warm, n_total);
  out.frames.reserve(static_cast<std::size_t>(n_total));
  out.source_frame.reserve(static_cast<std::size_t>(n_total));

  if (n_warm > 0) {
    const BvhLocalPose stand = warmup_pose(clip, map, first_local, floor_y);
    const int hold = static_cast<int>(std::floor(kWarmupHoldFraction * n_warm));
    for (int k = 0; k < std::min(n_warm, n_total); ++k) {
      const double w =
          k < hold ? 0.0 : smoothstep(static_cast<double>(k - hold + 1) / (n_warm - hold + 1));
      interpolate(stand, first_local, w, local);
      bvh_forward_kinematics(clip, local, g);
      out.frames.push_back(body_from_pose(map, g, scale, axes, translation));
      out.source_frame.push_back(-1);
    }
  }
  for (int k = 0; k < n_clip; ++k) {
    out.frames.push_back(to_world(raw[static_cast<std::size_t>(k)], scale, axes, translation));
    out.source_frame.push_back(std::min(first_u + k * step, static_cast<double>(last_row)));
  }
  for (BodyPose& p : out.frames) p.in_volume = inside(p, opts.volume_min, opts.volume_max);

  nlohmann::json axes_json = nlohmann::json::array();
  for (int r = 0; r < 3; ++r) axes_json.push_back({axes(r, 0), axes(r, 1), axes(r, 2)});
  out.transform = {
      {"source", clip.file},
      {"dialect", map.dialect},
      {"formula", "p_world = scale * world_from_bvh * p_bvh + translation"},
      {"scale", scale},
      {"scale_source", scale_source},
      {"world_from_bvh", axes_json},
      {"axes",
       "BVH +z (rest-pose forward) -> world +x, BVH +x (subject's left) -> world +y, "
       "BVH +y (up) -> world +z"},
      {"translation", to_json(translation)},
      {"centring",
       "mean horizontal pelvis position over the clip frames -> (0, 0); lowest "
       "ankle or toe-tip point over the clip frames -> z = 0"},
      {"bvh_conventions",
       "rotation channels compose in file order (R = R1 * R2 * R3, degrees); position channels "
       "replace the OFFSET's component; global = parent global * local"},
      {"rest_height_units", rest_height},
      {"height_m", out.height_m},
      {"joints", map.definitions_json()},
      {"truth",
       {{"head_top", "head_top"},
        {"neck", "head"},
        {"pelvis", "pelvis"},
        {"shoulder_l", "shoulder_l"},
        {"shoulder_r", "shoulder_r"},
        {"elbow_l", "elbow_l"},
        {"elbow_r", "elbow_r"},
        {"hand_l", "midpoint of wrist_l and finger_l"},
        {"hand_r", "midpoint of wrist_r and finger_r"},
        {"hip_l", "hip_l"},
        {"hip_r", "hip_r"},
        {"knee_l", "knee_l"},
        {"knee_r", "knee_r"},
        {"foot_l", "ankle_l"},
        {"foot_r", "ankle_r"}}},
      {"head_forward", "head joint's rest-pose +z axis, rotated with the head"},
      {"rest_frame_dropped", drop_rest},
      {"lead_in_rows_dropped", first_row},
      {"resample",
       {{"method",
         "slerp of every joint's local rotation, linear translation, between the two "
         "nearest motion rows"},
        {"source_fps", source_fps},
        {"frame_time_in_file", clip.frame_time},
        {"fps", opts.fps},
        {"first_source_frame", first_u},
        {"source_frames_per_frame", step},
        {"source_frame_of_frame_i",
         "first_source_frame + (i - warmup_frames) * "
         "source_frames_per_frame (rows counted from 0)"},
        {"start_s", opts.start_s}}},
      {"warmup",
       {{"frames", out.warmup_frames},
        {"seconds", opts.warmup_s},
        {"hold_frames", static_cast<int>(std::floor(kWarmupHoldFraction * n_warm))},
        {"pose",
         "standing, arms 22 degrees out, elbows slightly bent, feet apart, facing as the "
         "first clip frame; then smoothstep slerp into the first clip frame"}}},
      {"frames", static_cast<int>(out.frames.size())},
  };
  return out;
}

MotionClip load_motion(const MotionOptions& opts) {
  opts.check();
  const std::filesystem::path path = opts.bvh.empty() ? default_motion_path() : opts.bvh;
  return motion_from_bvh(parse_bvh(path), opts);
}

}  // namespace hullcap
