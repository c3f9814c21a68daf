#include "runtime/flow/frame_set.hpp"

#include <algorithm>

namespace hullcap {

std::int64_t FrameSet::earliest_capture_ns() const {
  if (camera_count <= 0) return 0;
  return *std::min_element(capture_ns.begin(), capture_ns.begin() + camera_count);
}

}  // namespace hullcap
