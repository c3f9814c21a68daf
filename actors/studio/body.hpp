// The performer's body: round cones (tapered capsules) and ellipsoids dressed
// on a BodyPose, each with a material (skin, hair, shirt, ...), and ray casting.
#pragma once

#include "runtime/core/joints.hpp"

#include <Eigen/Core>

#include <array>
#include <optional>
#include <string>
#include <vector>

namespace hullcap {

// What a surface point is. kHead is resolved per hit into face skin or hair
// (front half of the head by head_forward, hair at the back and top).
enum class Material : std::uint8_t { kSkin, kHair, kShirt, kTrousers, kShoes, kHead, kNeck };
inline constexpr int kNumAlbedos = 5;  // kSkin..kShoes have an albedo

enum class SkinTone { kLight, kMedium, kTan, kDark };
SkinTone parse_skin_tone(std::string_view s);  // "light" | "medium" | "tan" | "dark"; throws Error
std::string_view to_string(SkinTone t);

struct BodyOptions {
  double girth = 1.0;          // ratio: scales every limb and torso radius (0.6 .. 1.6)
  bool short_sleeves = false;  // bare (skin) forearms
  SkinTone skin_tone = SkinTone::kMedium;

  void check() const;  // throws hullcap::Error naming the bad field
};

// A round cone: the convex hull of two spheres (a, ra) and (b, rb). Made by
// make_round_cone(), which also fills the derived terms of the tangent cone.
struct RoundCone {
  Eigen::Vector3d a{0, 0, 0}, b{0, 0, 0};  // world metres
  double ra = 0, rb = 0;                   // metres
  // Derived: axis u = (b - a) / length; the lateral surface is radius
  // q(h) = c0 + c1 h for axial h in [h1, h2]; sin/cos of the half angle.
  Eigen::Vector3d u{0, 0, 1};
  double length = 0, h1 = 0, h2 = 0, c0 = 0, c1 = 0, sin_t = 0, cos_t = 1;
  bool sphere_only = false;  // one sphere contains the other: no lateral part
};
RoundCone make_round_cone(const Eigen::Vector3d& a, double ra, const Eigen::Vector3d& b, double rb);

// An ellipsoid: centre + orthonormal axes (columns of `axes`) + radii.
struct Ellipsoid {
  Eigen::Vector3d centre{0, 0, 0};
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();  // columns: unit axes in world coordinates
  Eigen::Vector3d radii{1, 1, 1};                      // metres along each axis
};

struct Primitive {
  enum class Kind : std::uint8_t { kRoundCone, kEllipsoid } kind = Kind::kRoundCone;
  Material material = Material::kShirt;
  // Which of the 15 joints' region this primitive belongs to (for truth tests
  // and debugging): the joint nearest the primitive's middle.
  Joint region = Joint::kPelvis;
  RoundCone cone;
  Ellipsoid ellipsoid;
  // World bounding box.
  Eigen::Vector3d box_min{0, 0, 0}, box_max{0, 0, 0};
};

struct Hit {
  double t = 0;                     // metres along the unit ray
  Eigen::Vector3d normal{0, 0, 1};  // unit, world
  int primitive = -1;
};

// The dressed body of one instant.
struct Body {
  std::vector<Primitive> primitives;
  // Head frame, for resolving face skin vs hair.
  Eigen::Vector3d head_centre{0, 0, 0};
  Eigen::Vector3d head_forward{1, 0, 0};
  Eigen::Vector3d head_up{0, 0, 1};
  double head_radius = 0.1;  // metres, the largest head radius
  double stature = 1.7;      // metres, estimated from the bone lengths

  // Material at a hit point (resolves kHead / kNeck into kSkin or kHair).
  [[nodiscard]] Material material_at(int primitive, const Eigen::Vector3d& point) const;
};

// Dresses a pose. Sizes come from the skeleton's bone lengths (stature) and
// options.girth; the truth joints lie inside the primitives of their region.
Body build_body(const BodyPose& pose, const BodyOptions& options);

// Nearest intersection of the ray origin + t dir (dir unit, t > 0).
std::optional<double> intersect(const Primitive& p, const Eigen::Vector3d& origin,
                                const Eigen::Vector3d& dir);
Eigen::Vector3d surface_normal(const Primitive& p, const Eigen::Vector3d& point);
// Nearest hit of the ray against all primitives (brute force; the renderer
// uses its own culled loop with the same intersect()).
std::optional<Hit> cast_ray(const Body& body, const Eigen::Vector3d& origin,
                            const Eigen::Vector3d& dir);
// True when `point` is inside any primitive (signed-distance test).
bool inside_body(const Body& body, const Eigen::Vector3d& point);

// Albedo (linear 0..1, RGB) of the materials for a skin tone.
std::array<Eigen::Vector3f, kNumAlbedos> material_albedos(SkinTone tone);

// A standing person (A-pose, feet apart, facing +x, left = +y) of the given
// stature centred at (x, y) on the floor: for tests and the empty-motion case.
BodyPose standing_pose(double stature = 1.75, double x = 0, double y = 0, double yaw = 0);

}  // namespace hullcap
