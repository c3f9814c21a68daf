// libFuzzer entry point: any byte string given to the BVH reader (and, when it
// parses, to the skeleton mapping and motion sampling) must give a value or a
// hullcap::Error. Anything else (a crash, a sanitizer report, a ContractError
// or other exception escaping) is a bug that libFuzzer reports.
#include "runtime/core/error.hpp"
#include "runtime/motion/bvh.hpp"
#include "runtime/motion/motion.hpp"

#include <cstddef>
#include <cstdint>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  hullcap::BvhClip clip;
  try {
    clip = hullcap::parse_bvh_text(text, "fuzz.bvh");
  } catch (const hullcap::Error&) {
    return 0;
  }
  // Keep each input's work small so the fuzzer explores instead of grinding.
  const double out_frames = clip.frames * clip.frame_time * 30.0;
  if (clip.joints.size() > 300 || clip.frames > 2000 || !(out_frames < 2000)) return 0;
  hullcap::MotionOptions opts;
  opts.fps = 30;
  opts.warmup_s = 0.2;
  try {
    hullcap::motion_from_bvh(clip, opts);
  } catch (const hullcap::Error&) {
    // Expected for skeletons we cannot map.
  }
  return 0;
}
