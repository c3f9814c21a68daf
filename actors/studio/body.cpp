#include "actors/studio/body.hpp"

#include "runtime/core/error.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>

namespace hullcap {

namespace {

using Eigen::Vector3d;

constexpr double kNominalStature = 1.75;  // metres: the size the radii below are tuned for

const Vector3d& J(const BodyPose& p, Joint j) { return p.joints[static_cast<std::size_t>(idx(j))]; }

// Unit vector of v with the component along `axis` removed, or `fallback`.
Vector3d orthogonal_unit(const Vector3d& v, const Vector3d& axis, const Vector3d& fallback) {
  Vector3d o = v - v.dot(axis) * axis;
  if (o.norm() < 1e-9) o = fallback - fallback.dot(axis) * axis;
  if (o.norm() < 1e-9) o = axis.unitOrthogonal();
  return o.normalized();
}

void set_box(Primitive& p) {
  if (p.kind == Primitive::Kind::kRoundCone) {
    const RoundCone& c = p.cone;
    const Vector3d ra = Vector3d::Constant(c.ra), rb = Vector3d::Constant(c.rb);
    p.box_min = (c.a - ra).cwiseMin(c.b - rb);
    p.box_max = (c.a + ra).cwiseMax(c.b + rb);
  } else {
    // Half extent of a rotated ellipsoid along world axis k: |row k of (axes * diag(radii))|.
    const Eigen::Matrix3d m = p.ellipsoid.axes * p.ellipsoid.radii.asDiagonal();
    const Vector3d half = m.rowwise().norm();
    p.box_min = p.ellipsoid.centre - half;
    p.box_max = p.ellipsoid.centre + half;
  }
}

Primitive cone(const Vector3d& a, double ra, const Vector3d& b, double rb, Material m,
               Joint region) {
  Primitive p;
  p.kind = Primitive::Kind::kRoundCone;
  p.material = m;
  p.region = region;
  p.cone = make_round_cone(a, ra, b, rb);
  set_box(p);
  return p;
}

Primitive ellipsoid(const Vector3d& centre, const Vector3d& x_axis, const Vector3d& y_axis,
                    const Vector3d& z_axis, const Vector3d& radii, Material m, Joint region) {
  Primitive p;
  p.kind = Primitive::Kind::kEllipsoid;
  p.material = m;
  p.region = region;
  p.ellipsoid.centre = centre;
  p.ellipsoid.axes.col(0) = x_axis;
  p.ellipsoid.axes.col(1) = y_axis;
  p.ellipsoid.axes.col(2) = z_axis;
  p.ellipsoid.radii = radii;
  set_box(p);
  return p;
}

// Nearest t > 0 at which the ray enters the sphere, or +inf.
double sphere_entry(const Vector3d& centre, double r, const Vector3d& o, const Vector3d& d) {
  const Vector3d w = o - centre;
  const double b = w.dot(d);
  const double c = w.squaredNorm() - r * r;
  const double disc = b * b - c;
  if (disc < 0) return INFINITY;
  const double s = std::sqrt(disc);
  double t = -b - s;
  if (t <= 1e-9) t = -b + s;  // origin inside: the exit (only for completeness)
  return t > 1e-9 ? t : INFINITY;
}

}  // namespace

SkinTone parse_skin_tone(std::string_view s) {
  if (s == "light") return SkinTone::kLight;
  if (s == "medium") return SkinTone::kMedium;
  if (s == "tan") return SkinTone::kTan;
  if (s == "dark") return SkinTone::kDark;
  throw Error(fmt::format("skin tone '{}' is not one of light, medium, tan, dark", s));
}

std::string_view to_string(SkinTone t) {
  switch (t) {
    case SkinTone::kLight:
      return "light";
    case SkinTone::kMedium:
      return "medium";
    case SkinTone::kTan:
      return "tan";
    case SkinTone::kDark:
      return "dark";
  }
  return "medium";
}

void BodyOptions::check() const {
  if (!(girth >= 0.6 && girth <= 1.6)) {
    throw Error(fmt::format("body: girth must be in [0.6, 1.6], got {}", girth));
  }
}

RoundCone make_round_cone(const Vector3d& a, double ra, const Vector3d& b, double rb) {
  HULLCAP_CHECK(ra > 0 && rb > 0, "round cone radii must be positive ({}, {})", ra, rb);
  RoundCone c;
  c.a = a;
  c.b = b;
  c.ra = ra;
  c.rb = rb;
  const Vector3d ba = b - a;
  c.length = ba.norm();
  if (c.length <= std::abs(ra - rb) + 1e-9) {
    // One sphere holds the other: the round cone is the larger sphere.
    c.sphere_only = true;
    if (rb > ra) {
      c.a = b;
      c.ra = rb;
    }
    c.b = c.a;
    c.rb = c.ra;
    return c;
  }
  c.u = ba / c.length;
  c.sin_t = (ra - rb) / c.length;
  c.cos_t = std::sqrt(std::max(0.0, 1.0 - c.sin_t * c.sin_t));
  c.h1 = ra * c.sin_t;
  c.h2 = c.length + rb * c.sin_t;
  c.c1 = -c.sin_t / c.cos_t;
  c.c0 = ra * c.cos_t - c.c1 * c.h1;
  return c;
}

std::optional<double> intersect(const Primitive& p, const Vector3d& o, const Vector3d& d) {
  if (p.kind == Primitive::Kind::kEllipsoid) {
    const Ellipsoid& e = p.ellipsoid;
    const Vector3d lo = (e.axes.transpose() * (o - e.centre)).cwiseQuotient(e.radii);
    const Vector3d ld = (e.axes.transpose() * d).cwiseQuotient(e.radii);
    const double a = ld.squaredNorm();
    const double b = lo.dot(ld);
    const double c = lo.squaredNorm() - 1.0;
    const double disc = b * b - a * c;
    if (disc < 0) return std::nullopt;
    const double t = (-b - std::sqrt(disc)) / a;
    if (t <= 1e-9) return std::nullopt;
    return t;
  }
  const RoundCone& c = p.cone;
  // The round cone is the union of its two end spheres and the frustum between
  // the tangent circles; the frustum's caps lie inside the spheres, so the
  // entry point is the nearest of the sphere entries and the lateral hits.
  double best = sphere_entry(c.a, c.ra, o, d);
  if (!c.sphere_only) {
    best = std::min(best, sphere_entry(c.b, c.rb, o, d));
    const Vector3d w0 = o - c.a;
    const double h0 = w0.dot(c.u);
    const double hd = d.dot(c.u);
    const double q0 = c.c0 + c.c1 * h0;
    const double qa = 1.0 - hd * hd - c.c1 * c.c1 * hd * hd;
    const double qb = 2.0 * (w0.dot(d) - h0 * hd - c.c1 * hd * q0);
    const double qc = w0.squaredNorm() - h0 * h0 - q0 * q0;
    auto consider = [&](double t) {
      if (t <= 1e-9 || t >= best) return;
      const double h = h0 + t * hd;
      if (h >= c.h1 && h <= c.h2) best = t;
    };
    if (std::abs(qa) > 1e-12) {
      const double disc = qb * qb - 4.0 * qa * qc;
      if (disc >= 0) {
        const double s = std::sqrt(disc);
        consider((-qb - s) / (2.0 * qa));
        consider((-qb + s) / (2.0 * qa));
      }
    } else if (std::abs(qb) > 1e-12) {
      consider(-qc / qb);
    }
  }
  if (!std::isfinite(best)) return std::nullopt;
  return best;
}

Vector3d surface_normal(const Primitive& p, const Vector3d& x) {
  if (p.kind == Primitive::Kind::kEllipsoid) {
    const Ellipsoid& e = p.ellipsoid;
    const Vector3d local = e.axes.transpose() * (x - e.centre);
    const Vector3d grad = local.cwiseQuotient(e.radii.cwiseProduct(e.radii));
    return (e.axes * grad).normalized();
  }
  const RoundCone& c = p.cone;
  if (c.sphere_only) return (x - c.a).normalized();
  const Vector3d w = x - c.a;
  const double h = w.dot(c.u);
  if (h <= c.h1) return w.normalized();
  if (h >= c.h2) return (x - c.b).normalized();
  const Vector3d radial = orthogonal_unit(w, c.u, Vector3d::UnitX());
  return (c.cos_t * radial + c.sin_t * c.u).normalized();
}

std::optional<Hit> cast_ray(const Body& body, const Vector3d& origin, const Vector3d& dir) {
  std::optional<Hit> best;
  for (std::size_t i = 0; i < body.primitives.size(); ++i) {
    const auto t = intersect(body.primitives[i], origin, dir);
    if (t && (!best || *t < best->t)) {
      best = Hit{*t, Vector3d::Zero(), static_cast<int>(i)};
    }
  }
  if (best) {
    best->normal = surface_normal(body.primitives[static_cast<std::size_t>(best->primitive)],
                                  origin + best->t * dir);
  }
  return best;
}

bool inside_body(const Body& body, const Vector3d& x) {
  for (const Primitive& p : body.primitives) {
    if (p.kind == Primitive::Kind::kEllipsoid) {
      const Ellipsoid& e = p.ellipsoid;
      if ((e.axes.transpose() * (x - e.centre)).cwiseQuotient(e.radii).squaredNorm() < 1.0) {
        return true;
      }
      continue;
    }
    const RoundCone& c = p.cone;
    if ((x - c.a).norm() < c.ra || (x - c.b).norm() < c.rb) return true;
    if (c.sphere_only) continue;
    const Vector3d w = x - c.a;
    const double h = w.dot(c.u);
    if (h >= c.h1 && h <= c.h2 && (w - h * c.u).norm() < c.c0 + c.c1 * h) return true;
  }
  return false;
}

Material Body::material_at(int primitive, const Vector3d& point) const {
  const Material m = primitives[static_cast<std::size_t>(primitive)].material;
  if (m != Material::kHead && m != Material::kNeck) return m;
  const Vector3d local = point - head_centre;
  const double forward = local.dot(head_forward) / head_radius;
  if (m == Material::kNeck) return forward > 0.0 ? Material::kSkin : Material::kHair;
  // Face: the front half below the hairline; hair elsewhere (back and top).
  const double up = local.dot(head_up) / head_radius;
  return forward > 0.1 && up < 0.45 ? Material::kSkin : Material::kHair;
}

Body build_body(const BodyPose& pose, const BodyOptions& options) {
  options.check();
  for (const auto& j : pose.joints) {
    if (!j.allFinite()) throw Error("body: pose has non-finite joint positions");
  }
  Body body;
  const auto bone = [&](Joint a, Joint b) { return (J(pose, a) - J(pose, b)).norm(); };
  // Stature from bone lengths, so it does not change with the pose: head,
  // trunk, mean leg, plus the ankle height.
  const double leg =
      0.5 * (bone(Joint::kHipL, Joint::kKneeL) + bone(Joint::kHipR, Joint::kKneeR) +
             bone(Joint::kKneeL, Joint::kFootL) + bone(Joint::kKneeR, Joint::kFootR));
  body.stature = bone(Joint::kHeadTop, Joint::kNeck) + bone(Joint::kNeck, Joint::kPelvis) +
                 0.08 /* pelvis to hip joints */ + leg + 0.07 /* ankle height */;
  body.stature = std::clamp(body.stature, 0.5, 2.6);
  const double s = body.stature / kNominalStature;
  const double g = options.girth;
  const double gs = s * g;             // radii of limbs and trunk
  const double hs = s * std::sqrt(g);  // hands and head grow less with girth

  const Vector3d& head_top = J(pose, Joint::kHeadTop);
  const Vector3d& neck = J(pose, Joint::kNeck);
  const Vector3d& pelvis = J(pose, Joint::kPelvis);
  const Vector3d& sl = J(pose, Joint::kShoulderL);
  const Vector3d& sr = J(pose, Joint::kShoulderR);
  const Vector3d& hl = J(pose, Joint::kHipL);
  const Vector3d& hr = J(pose, Joint::kHipR);
  const Vector3d shoulder_c = 0.5 * (sl + sr);

  // Head: an ellipsoid from the neck junction to the head top, facing head_forward.
  Vector3d head_up = head_top - neck;
  const double head_len = std::max(head_up.norm(), 0.05 * s);
  head_up = head_up.norm() > 1e-9 ? head_up.normalized() : Vector3d::UnitZ();
  const Vector3d fwd = orthogonal_unit(pose.head_forward, head_up, (sl - sr).cross(head_up));
  const Vector3d left = head_up.cross(fwd);
  body.head_up = head_up;
  body.head_forward = fwd;
  body.head_centre = neck + 0.5 * head_len * head_up + 0.01 * s * fwd;
  const Vector3d head_radii(0.097 * hs, 0.08 * hs, 0.5 * head_len + 0.02 * s);
  body.head_radius = head_radii.maxCoeff();
  body.primitives.push_back(ellipsoid(body.head_centre, fwd, left, head_up, head_radii,
                                      Material::kHead, Joint::kHeadTop));
  // Neck: from the top of the trunk into the head.
  body.primitives.push_back(cone(shoulder_c - 0.02 * s * head_up, 0.06 * gs,
                                 neck + 0.03 * s * head_up, 0.05 * gs, Material::kNeck,
                                 Joint::kNeck));

  // Trunk: a chest and an abdomen ellipsoid bending at the chest point,
  // built up from the trunk's base. Skeletons put their root ("pelvis")
  // joint where their author chose: the CMU mb and max skeletons 0.10-0.11 m
  // above the hip joints' centre (s = 0.86), the daz one 2.6 cm below it,
  // where an abdomen built from the root hung down between the thighs to
  // 19 cm below the hip joints. The base is the root joint, raised along the
  // trunk where needed to lie at least kBaseAboveHips · s above the hips.
  constexpr double kBaseAboveHips = 0.1;
  Vector3d base = pelvis;
  {
    const Vector3d hip_c = 0.5 * (hl + hr);
    const Vector3d v = shoulder_c - hip_c;
    const Vector3d up = v.norm() > 1e-6 ? v.normalized() : Vector3d::UnitZ();
    base += std::max(0.0, kBaseAboveHips * s - (pelvis - hip_c).dot(up)) * up;
  }
  const Vector3d trunk = shoulder_c - base;
  Vector3d mid = base + 0.55 * trunk;
  {
    // The chest point bends the spine; ignore it if it is far from the trunk
    // (a pose source that does not fill it).
    const Vector3d c = pose.chest;
    const double along =
        trunk.squaredNorm() > 1e-12 ? (c - base).dot(trunk) / trunk.squaredNorm() : -1;
    if (along > 0.2 && along < 0.9 && (c - (base + along * trunk)).norm() < 0.15 * s) mid = c;
  }
  const Vector3d up_chest =
      (shoulder_c - mid).norm() > 1e-6 ? (shoulder_c - mid).normalized() : Vector3d::UnitZ();
  const Vector3d up_abdomen =
      (mid - base).norm() > 1e-6 ? (mid - base).normalized() : Vector3d::UnitZ();
  const Vector3d lat_chest = orthogonal_unit(sl - sr, up_chest, Vector3d::UnitY());
  const Vector3d lat_hips = orthogonal_unit(hl - hr, up_abdomen, lat_chest);
  const Vector3d fwd_chest = lat_chest.cross(up_chest);
  const Vector3d fwd_hips = lat_hips.cross(up_abdomen);
  const double chest_len = (shoulder_c - mid).norm();
  const double abdomen_len = (mid - base).norm();
  const double shoulder_half = 0.5 * (sl - sr).norm();
  const double hip_half = 0.5 * (hl - hr).norm();
  body.primitives.push_back(
      ellipsoid(mid + 0.3 * chest_len * up_chest, fwd_chest, lat_chest, up_chest,
                Vector3d(0.115 * gs, std::max(0.8 * shoulder_half, 0.05) * g + 0.02 * s,
                         0.75 * chest_len + 0.07 * s),
                Material::kShirt, Joint::kNeck));
  body.primitives.push_back(
      ellipsoid(base + 0.45 * abdomen_len * up_abdomen, fwd_hips, lat_hips, up_abdomen,
                Vector3d(0.11 * gs, std::max(hip_half + 0.07 * s, 0.12 * s) * g,
                         0.62 * abdomen_len + 0.07 * s),
                Material::kShirt, Joint::kPelvis));
  // Shoulders, and the hips block that joins the thighs.
  body.primitives.push_back(cone(shoulder_c - 0.05 * s * up_chest, 0.07 * gs, sl, 0.055 * gs,
                                 Material::kShirt, Joint::kShoulderL));
  body.primitives.push_back(cone(shoulder_c - 0.05 * s * up_chest, 0.07 * gs, sr, 0.055 * gs,
                                 Material::kShirt, Joint::kShoulderR));
  body.primitives.push_back(
      cone(hl, 0.085 * gs, hr, 0.085 * gs, Material::kTrousers, Joint::kPelvis));

  // Limbs, one side at a time.
  struct Side {
    Joint shoulder, elbow, hand, hip, knee, foot;
    Vector3d wrist, finger, toe;
  };
  const Side sides[2] = {
      {Joint::kShoulderL, Joint::kElbowL, Joint::kHandL, Joint::kHipL, Joint::kKneeL, Joint::kFootL,
       pose.wrist_l, pose.finger_l, pose.toe_l},
      {Joint::kShoulderR, Joint::kElbowR, Joint::kHandR, Joint::kHipR, Joint::kKneeR, Joint::kFootR,
       pose.wrist_r, pose.finger_r, pose.toe_r},
  };
  const Material forearm = options.short_sleeves ? Material::kSkin : Material::kShirt;
  for (const Side& side : sides) {
    const Vector3d& shoulder = J(pose, side.shoulder);
    const Vector3d& elbow = J(pose, side.elbow);
    const Vector3d& hand = J(pose, side.hand);
    // The pose gives the wrist and finger tips; if they are missing (zero or
    // far off), place them on the forearm line around the hand centre.
    Vector3d wrist = side.wrist, finger = side.finger;
    const Vector3d forearm_dir =
        (hand - elbow).norm() > 1e-6 ? (hand - elbow).normalized() : Vector3d::UnitZ() * -1.0;
    if ((wrist - hand).norm() > 0.2 * s || (wrist - hand).norm() < 1e-6) {
      wrist = hand - 0.08 * s * forearm_dir;
    }
    if ((finger - hand).norm() > 0.2 * s || (finger - hand).norm() < 1e-6) {
      finger = hand + (hand - wrist);
    }
    body.primitives.push_back(
        cone(shoulder, 0.052 * gs, elbow, 0.04 * gs, Material::kShirt, side.shoulder));
    body.primitives.push_back(cone(elbow, 0.04 * gs, wrist, 0.03 * gs, forearm, side.elbow));
    body.primitives.push_back(
        cone(wrist, 0.03 * hs, finger, 0.022 * hs, Material::kSkin, side.hand));
    body.primitives.push_back(cone(hand, 0.036 * hs, hand, 0.036 * hs, Material::kSkin, side.hand));

    const Vector3d& hip = J(pose, side.hip);
    const Vector3d& knee = J(pose, side.knee);
    const Vector3d& ankle = J(pose, side.foot);
    Vector3d toe = side.toe;
    if ((toe - ankle).norm() > 0.35 * s || (toe - ankle).norm() < 1e-6) {
      // No toe point: a foot pointing forwards along the hips' facing.
      toe = ankle + 0.15 * s * fwd_hips - 0.05 * s * Vector3d::UnitZ();
    }
    body.primitives.push_back(
        cone(hip, 0.08 * gs, knee, 0.055 * gs, Material::kTrousers, side.hip));
    body.primitives.push_back(
        cone(knee, 0.052 * gs, ankle, 0.04 * gs, Material::kTrousers, side.knee));
    body.primitives.push_back(
        cone(ankle, 0.045 * hs, toe, 0.035 * hs, Material::kShoes, side.foot));
  }
  return body;
}

std::array<Eigen::Vector3f, kNumAlbedos> material_albedos(SkinTone tone) {
  // Skin albedos: the UCI skin set's RGB medians per brightness band, divided
  // by the renderer's typical shading (about 0.85) so that lit skin pixels
  // land in the range a skin classifier trained on real skin expects.
  Eigen::Vector3f skin(200, 145, 112);
  switch (tone) {
    case SkinTone::kLight:
      skin = {226, 168, 138};
      break;
    case SkinTone::kMedium:
      skin = {200, 145, 112};
      break;
    case SkinTone::kTan:
      skin = {175, 117, 80};
      break;
    case SkinTone::kDark:
      skin = {134, 89, 62};
      break;
  }
  skin = (skin / 0.85f).cwiseMin(255.0f);
  return {{
      skin / 255.0f, Eigen::Vector3f(30, 22, 18) / 255.0f,  // hair: near black
      Eigen::Vector3f(40, 75, 165) / 255.0f,                // shirt: blue
      Eigen::Vector3f(52, 52, 62) / 255.0f,                 // trousers: dark grey
      Eigen::Vector3f(28, 28, 30) / 255.0f,                 // shoes: black
  }};
}

BodyPose standing_pose(double stature, double x, double y, double yaw) {
  const double s = stature / kNominalStature;
  BodyPose p;
  auto set = [&](Joint j, double fx, double ly, double z) {
    p.joints[static_cast<std::size_t>(idx(j))] = Vector3d(fx, ly, z) * s;
  };
  // Facing +x, the subject's left is +y. Arms hang 25 degrees out (A-pose).
  set(Joint::kHeadTop, 0.0, 0.0, 1.75);
  set(Joint::kNeck, 0.0, 0.0, 1.56);
  set(Joint::kPelvis, 0.0, 0.0, 1.0);
  set(Joint::kShoulderL, 0.0, 0.18, 1.45);
  set(Joint::kShoulderR, 0.0, -0.18, 1.45);
  const double ca = std::cos(25.0 * M_PI / 180.0), sa = std::sin(25.0 * M_PI / 180.0);
  set(Joint::kElbowL, 0.0, 0.18 + 0.28 * sa, 1.45 - 0.28 * ca);
  set(Joint::kElbowR, 0.0, -0.18 - 0.28 * sa, 1.45 - 0.28 * ca);
  const double wrist_l_y = 0.18 + 0.54 * sa, wrist_z = 1.45 - 0.54 * ca;
  set(Joint::kHandL, 0.0, wrist_l_y + 0.09 * sa, wrist_z - 0.09 * ca);
  set(Joint::kHandR, 0.0, -wrist_l_y - 0.09 * sa, wrist_z - 0.09 * ca);
  set(Joint::kHipL, 0.0, 0.09, 0.92);
  set(Joint::kHipR, 0.0, -0.09, 0.92);
  set(Joint::kKneeL, 0.01, 0.12, 0.5);
  set(Joint::kKneeR, 0.01, -0.12, 0.5);
  set(Joint::kFootL, 0.0, 0.15, 0.08);
  set(Joint::kFootR, 0.0, -0.15, 0.08);
  p.wrist_l = Vector3d(0.0, wrist_l_y, wrist_z) * s;
  p.wrist_r = Vector3d(0.0, -wrist_l_y, wrist_z) * s;
  p.finger_l = Vector3d(0.0, wrist_l_y + 0.18 * sa, wrist_z - 0.18 * ca) * s;
  p.finger_r = Vector3d(0.0, -wrist_l_y - 0.18 * sa, wrist_z - 0.18 * ca) * s;
  p.toe_l = Vector3d(0.16, 0.16, 0.03) * s;
  p.toe_r = Vector3d(0.16, -0.16, 0.03) * s;
  p.chest = Vector3d(0.0, 0.0, 1.28) * s;
  p.head_forward = Vector3d::UnitX();
  const Eigen::Matrix3d rot = Eigen::AngleAxisd(yaw, Vector3d::UnitZ()).toRotationMatrix();
  const Vector3d shift(x, y, 0);
  for (auto& j : p.joints) j = rot * j + shift;
  for (Vector3d* v :
       {&p.toe_l, &p.toe_r, &p.wrist_l, &p.wrist_r, &p.finger_l, &p.finger_r, &p.chest}) {
    *v = rot * *v + shift;
  }
  p.head_forward = rot * p.head_forward;
  return p;
}

}  // namespace hullcap
