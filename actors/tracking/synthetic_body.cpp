#include "actors/tracking/synthetic_body.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>

namespace hullcap {
namespace {

using Vec3 = Eigen::Vector3d;

// The head top (the Head joint's End Site), / height: how high, how far
// ahead of the spine; and the default head segment (PuppetParams::head_length).
constexpr double kHeadTopZ = 0.987;
constexpr double kHeadTopAhead = 0.005;
constexpr double kDefaultHeadLength = 0.065;

Vec3& J(Joints15& j, Joint k) { return j[static_cast<std::size_t>(idx(k))]; }

// Unit direction for a limb hanging down, rotated forward by flex and
// sideways (towards side_sign * y) by abd, in the body frame (x forward, y left).
Vec3 limb_dir(double flex, double abd, double side_sign) {
  return Vec3(std::sin(flex) * std::cos(abd), side_sign * std::sin(abd),
              -std::cos(flex) * std::cos(abd))
      .normalized();
}

struct Prim {
  Vec3 a, b;
  double ra, rb;
  bool skin;
  Vec3 skin_dir;  // for the head: skin where (p - a) . skin_dir > 0; zero = whole primitive
};

bool inside(const Prim& p, const Vec3& q) {
  const Vec3 ab = p.b - p.a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((q - p.a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  const double r = p.ra + (p.rb - p.ra) * t;
  return (p.a + t * ab - q).squaredNorm() <= r * r;
}

}  // namespace

BodyPose puppet_pose(const PuppetParams& pp) {
  const double h = pp.height;
  BodyPose pose;
  Joints15& j = pose.joints;
  // Body frame: x forward, y left, z up, root on the floor at the origin.
  // Proportions (fractions of the standing height h) of the CMU skeletons
  // the studio is driven by: a short head segment (Head joint to its End
  // Site), a long shank, a short forearm.
  const double hip_z = 0.589 * h;
  J(j, Joint::kNeck) = Vec3(0, 0, (kHeadTopZ - pp.head_length) * h);
  J(j, Joint::kHeadTop) = Vec3(kHeadTopAhead * h, 0, kHeadTopZ * h);
  {
    // Neck flexion: the Head joint and its End Site turn forward about the
    // base of the neck (where the voxelised neck starts).
    const Vec3 base(0, 0, 0.862 * h);
    const double cf = std::cos(pp.neck_flexion), sf = std::sin(pp.neck_flexion);
    for (Joint k : {Joint::kNeck, Joint::kHeadTop}) {
      const Vec3 d = J(j, k) - base;
      J(j, k) = base + Vec3(cf * d.x() + sf * d.z(), d.y(), cf * d.z() - sf * d.x());
    }
  }
  J(j, Joint::kPelvis) = Vec3(0, 0, 0.642 * h);
  pose.chest = Vec3(0, 0, 0.80 * h);
  for (int s = 0; s < 2; ++s) {
    const double side = s == 0 ? 1.0 : -1.0;  // left = +y
    const Joint sh = s == 0 ? Joint::kShoulderL : Joint::kShoulderR;
    const Joint el = s == 0 ? Joint::kElbowL : Joint::kElbowR;
    const Joint ha = s == 0 ? Joint::kHandL : Joint::kHandR;
    const Joint hi = s == 0 ? Joint::kHipL : Joint::kHipR;
    const Joint kn = s == 0 ? Joint::kKneeL : Joint::kKneeR;
    const Joint ft = s == 0 ? Joint::kFootL : Joint::kFootR;
    const auto i = static_cast<std::size_t>(s);
    J(j, sh) = Vec3(pp.shoulder_forward * h, side * 0.13 * h, 0.822 * h);
    const Vec3 du = limb_dir(pp.arm_flexion[i], pp.arm_abduction[i], side);
    J(j, el) = J(j, sh) + du * pp.upper_arm * h;
    // The forearm bends towards the front (or up when the arm points forward).
    Vec3 fwd = Vec3::UnitX() - du.dot(Vec3::UnitX()) * du;
    if (fwd.norm() < 1e-3) fwd = Vec3::UnitZ() - du.dot(Vec3::UnitZ()) * du;
    fwd.normalize();
    const Vec3 df = (du * std::cos(pp.elbow_flexion[i]) + fwd * std::sin(pp.elbow_flexion[i]));
    Vec3& wrist = s == 0 ? pose.wrist_l : pose.wrist_r;
    Vec3& finger = s == 0 ? pose.finger_l : pose.finger_r;
    wrist = J(j, el) + df * pp.forearm * h;
    J(j, ha) = wrist + df * 0.03 * h;
    finger = wrist + df * 0.06 * h;
    J(j, hi) = Vec3(pp.hip_forward * h, side * 0.058 * h, hip_z);
    const Vec3 dt = limb_dir(pp.hip_flexion[i], pp.hip_abduction[i], side);
    J(j, kn) = J(j, hi) + dt * 0.25 * h;
    const Vec3 dc = limb_dir(pp.hip_flexion[i] - pp.knee_flexion[i], pp.hip_abduction[i], side);
    J(j, ft) = J(j, kn) + dc * 0.29 * h;
    Vec3& toe = s == 0 ? pose.toe_l : pose.toe_r;
    // The foot turns with the shank towards the floor, keeps its length, and
    // points (turns in the sagittal plane towards the shank's line) by foot_point.
    const Vec3 flat =
        Vec3(0.11 * std::cos(pp.hip_flexion[i] - pp.knee_flexion[i]), 0, -0.03).normalized();
    const Vec3 across = flat.cross(dc);
    const Vec3 foot_dir =
        pp.foot_point[i] != 0 && across.norm() > 1e-9
            ? Vec3(Eigen::AngleAxisd(pp.foot_point[i], across.normalized()) * flat)
            : flat;
    toe = J(j, ft) + foot_dir * (0.114 * h);
  }
  // Stand the lowest foot point on the floor.
  double low = std::min({J(j, Joint::kFootL).z() - 0.027 * h, J(j, Joint::kFootR).z() - 0.027 * h,
                         pose.toe_l.z() - 0.012 * h, pose.toe_r.z() - 0.012 * h});
  const Eigen::Matrix3d rot = Eigen::AngleAxisd(pp.yaw, Vec3::UnitZ()).toRotationMatrix();
  const Vec3 shift(pp.position.x(), pp.position.y(), -low);
  auto place = [&](Vec3& p) { p = rot * p + shift; };
  for (Vec3& p : j) place(p);
  for (Vec3* p : {&pose.toe_l, &pose.toe_r, &pose.wrist_l, &pose.wrist_r, &pose.finger_l,
                  &pose.finger_r, &pose.chest}) {
    place(*p);
  }
  const double face_down = pp.neck_flexion + pp.head_nod;
  pose.head_forward = rot * Vec3(std::cos(face_down), 0, -std::sin(face_down));
  pose.in_volume = true;
  return pose;
}

void voxelise_body(const BodyPose& pose, const GridSpec& grid, SyntheticSets& out,
                   const VoxeliseOptions& options) {
  const Joints15& j = pose.joints;
  const auto at = [&](Joint k) { return j[static_cast<std::size_t>(idx(k))]; };
  // Scale and trunk axis from the pelvis to the shoulders (the neck may bend).
  const Vec3 shoulders = 0.5 * (at(Joint::kShoulderL) + at(Joint::kShoulderR));
  const double h = (shoulders - at(Joint::kPelvis)).norm() / 0.18;
  const Vec3 up = (shoulders - at(Joint::kPelvis)).normalized();
  // The neck runs from its base on the trunk through the Head joint (neck
  // flexion bends it forward), the head sits on it.
  const Vec3 neck_base = at(Joint::kPelvis) + up * 0.22 * h;
  const Vec3 neck_axis = (at(Joint::kNeck) - neck_base).normalized();
  const Vec3 head_c = at(Joint::kNeck) + neck_axis * 0.032 * h;
  const double head_r = 0.05 * h;
  // A head segment longer than the default's (PuppetParams::head_length)
  // stretches the head sphere into a capsule along the neck by the excess.
  const double excess = (at(Joint::kHeadTop) - at(Joint::kNeck)).norm() -
                        std::hypot(kHeadTopAhead, kDefaultHeadLength) * h;
  const Vec3 head_hi = excess > 1e-4 * h ? Vec3(head_c + neck_axis * excess) : head_c;
  std::vector<Prim> prims;
  prims.push_back({head_c, head_hi, head_r, head_r, options.skin_face, pose.head_forward});
  const Vec3 none = Vec3::Zero();
  prims.push_back({neck_base, head_c, 0.033 * h, 0.033 * h, false, none});
  prims.push_back({at(Joint::kPelvis), pose.chest, 0.07 * h, 0.075 * h, false, none});
  prims.push_back({pose.chest, neck_base - up * 0.01 * h, 0.075 * h, 0.045 * h, false, none});
  for (int s = 0; s < 2; ++s) {
    const bool l = s == 0;
    const Vec3 sh = at(l ? Joint::kShoulderL : Joint::kShoulderR);
    const Vec3 el = at(l ? Joint::kElbowL : Joint::kElbowR);
    const Vec3 wr = l ? pose.wrist_l : pose.wrist_r;
    const Vec3 fi = l ? pose.finger_l : pose.finger_r;
    const Vec3 hi = at(l ? Joint::kHipL : Joint::kHipR);
    const Vec3 kn = at(l ? Joint::kKneeL : Joint::kKneeR);
    const Vec3 ft = at(l ? Joint::kFootL : Joint::kFootR);
    const Vec3 toe = l ? pose.toe_l : pose.toe_r;
    const bool hand_skin = l ? options.skin_hand_l : options.skin_hand_r;
    prims.push_back({pose.chest + up * 0.05 * h, sh, 0.05 * h, 0.035 * h, false, none});
    prims.push_back({sh, el, 0.032 * h, 0.026 * h, false, none});
    prims.push_back({el, wr, 0.025 * h, 0.02 * h, false, none});
    prims.push_back({wr + (fi - wr) * 0.15, fi, 0.024 * h, 0.018 * h, hand_skin, none});
    prims.push_back({at(Joint::kPelvis), hi, 0.07 * h, 0.055 * h, false, none});
    prims.push_back({hi, kn, 0.05 * h, 0.035 * h, false, none});
    prims.push_back({kn, ft, 0.033 * h, 0.024 * h, false, none});
    prims.push_back({ft, toe, 0.025 * h, 0.015 * h, false, none});
  }

  out.hull.reset(grid);
  Occupancy skin(grid);
  Occupancy cloth(grid);
  const Vec3 vs = grid.voxel_size();
  for (const Prim& p : prims) {
    const double r = std::max(p.ra, p.rb);
    const Vec3 lo = p.a.cwiseMin(p.b).array() - r;
    const Vec3 hi = p.a.cwiseMax(p.b).array() + r;
    const Eigen::Vector3i l0 = ((lo - grid.min).cwiseQuotient(vs).array().floor()).cast<int>();
    const Eigen::Vector3i l1 = ((hi - grid.min).cwiseQuotient(vs).array().ceil()).cast<int>();
    for (int z = std::max(l0.z(), 0); z <= std::min(l1.z(), grid.nz - 1); ++z) {
      for (int y = std::max(l0.y(), 0); y <= std::min(l1.y(), grid.ny - 1); ++y) {
        for (int x = std::max(l0.x(), 0); x <= std::min(l1.x(), grid.nx - 1); ++x) {
          const Vec3 c = grid.centre(x, y, z);
          if (!inside(p, c)) continue;
          out.hull.set(x, y, z);
          const bool is_skin =
              p.skin && (p.skin_dir.isZero() || (c - p.a).dot(p.skin_dir) > 0.2 * p.ra);
          (is_skin ? skin : cloth).set(x, y, z);
        }
      }
    }
  }
  // Surface: fewer than 26 occupied neighbours (outside the grid is empty).
  out.surface.clear();
  out.skin.clear();
  for (int z = 0; z < grid.nz; ++z) {
    for (int y = 0; y < grid.ny; ++y) {
      for (int x = 0; x < grid.nx; ++x) {
        const std::uint32_t i = grid.index(x, y, z);
        if (!out.hull.get(i)) continue;
        int n = 0;
        for (int dz = -1; dz <= 1; ++dz)
          for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
              if ((dx | dy | dz) == 0) continue;
              const int xx = x + dx;
              const int yy = y + dy;
              const int zz = z + dz;
              n += grid.inside(xx, yy, zz) && out.hull.get(xx, yy, zz) ? 1 : 0;
            }
        if (n == 26) continue;
        out.surface.push_back(i);
        // Sleeves and collars cover skin: clothing wins where both overlap.
        if (skin.get(i) && !cloth.get(i)) out.skin.push_back(i);
      }
    }
  }
}

}  // namespace hullcap
