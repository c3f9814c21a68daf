// libFuzzer entry point for the text files a user hands hullcap besides BVH:
// rig.yaml (OpenCV FileStorage), take.json, the lines of poses.jsonl /
// truth.jsonl, and a body file (hullcap run --body). The first byte picks the parser, the rest is
// the file's text. Each must give a value or a hullcap::Error; a crash, a sanitizer report or any
// other exception escaping is a bug that libFuzzer reports.
#include "actors/tracking/body_json.hpp"
#include "runtime/core/error.hpp"
#include "runtime/geometry/camera.hpp"
#include "runtime/poses/poses_io.hpp"
#include "runtime/take/take.hpp"

#include <nlohmann/json.hpp>

#include <cstddef>
#include <cstdint>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::string text(reinterpret_cast<const char*>(data) + 1, size - 1);
  try {
    switch (data[0] % 5) {
      case 0:
        (void)hullcap::parse_rig(text, "fuzz/rig.yaml");
        break;
      case 1: {
        const nlohmann::json j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
        if (!j.is_discarded()) (void)hullcap::TakeInfo::from_json(j, "fuzz/take.json");
        break;
      }
      case 2:
        (void)hullcap::parse_pose_line(text, "fuzz/poses.jsonl:1");
        break;
      case 3:
        (void)hullcap::parse_truth_line(text, "fuzz/truth.jsonl:1");
        break;
      default: {
        const nlohmann::json j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
        if (!j.is_discarded()) (void)hullcap::anthropometry_from_json(j, "fuzz/body.json");
        break;
      }
    }
  } catch (const hullcap::Error&) {
    // The expected outcome for malformed input.
  }
  return 0;
}
