#include "runtime/core/joints.hpp"

namespace hullcap {

std::string_view joint_name(Joint j) { return kJointNames[static_cast<std::size_t>(idx(j))]; }

std::optional<Joint> joint_from_name(std::string_view name) {
  for (int i = 0; i < kNumJoints; ++i) {
    if (kJointNames[static_cast<std::size_t>(i)] == name) return static_cast<Joint>(i);
  }
  return std::nullopt;
}

}  // namespace hullcap
