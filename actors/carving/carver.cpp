#include "actors/carving/carver.hpp"

#include "actors/carving/cpu_carver.hpp"
#include "actors/carving/gold_carver.hpp"

#if defined(HULLCAP_HAVE_EGL)
#include "actors/carving/egl/egl_carver.hpp"
#endif

namespace hullcap {

void CarveOptions::check() const {
  grid.check(kMaxCarveVoxels);
  if (threads < 0) {
    throw Error(fmt::format("carving: 'threads' must be >= 0 (0 = TBB default), got {}", threads));
  }
}

Expected<std::unique_ptr<Carver>> Carver::create(const CarveOptions& options) {
  options.check();
  switch (options.backend) {
    case CarveBackend::kGold:
      return std::unique_ptr<Carver>(std::make_unique<GoldCarver>(options));
    case CarveBackend::kCpu:
      return std::unique_ptr<Carver>(std::make_unique<CpuCarver>(options));
    case CarveBackend::kEgl:
#if defined(HULLCAP_HAVE_EGL)
      return create_egl_carver(options);
#else
      return Expected<std::unique_ptr<Carver>>::failure(
          "carving backend 'egl': this hullcap was built without EGL (configure with "
          "-DHULLCAP_WITH_EGL=ON and the EGL development packages); use --backend cpu");
#endif
  }
  throw Error("carving: unknown backend");
}

CarveBackend parse_carve_backend(const std::string& name) {
  if (name == "gold") return CarveBackend::kGold;
  if (name == "cpu") return CarveBackend::kCpu;
  if (name == "egl") return CarveBackend::kEgl;
  throw Error(fmt::format("carving backend '{}': expected gold, cpu or egl", name));
}

std::string to_string(CarveBackend backend) {
  switch (backend) {
    case CarveBackend::kGold:
      return "gold";
    case CarveBackend::kCpu:
      return "cpu";
    case CarveBackend::kEgl:
      return "egl";
  }
  return "unknown";
}

void check_carve_inputs(const Rig& rig, const std::vector<cv::Mat>& masks) {
  if (rig.size() == 0) throw Error("carving: the rig has no cameras");
  if (static_cast<int>(masks.size()) != rig.size()) {
    throw Error(fmt::format("carving: {} masks for a rig of {} cameras (one mask per camera)",
                            masks.size(), rig.size()));
  }
  for (int i = 0; i < rig.size(); ++i) {
    const Camera& cam = rig.cameras[static_cast<std::size_t>(i)];
    const cv::Mat& m = masks[static_cast<std::size_t>(i)];
    if (m.type() != CV_8UC1) {
      throw Error(
          fmt::format("carving: mask {} ({}) must be CV_8UC1 (8-bit, 1 channel)", i, cam.name));
    }
    if (m.cols != cam.width || m.rows != cam.height) {
      throw Error(fmt::format("carving: mask {} ({}) is {}x{}, camera is {}x{}", i, cam.name,
                              m.cols, m.rows, cam.width, cam.height));
    }
  }
}

}  // namespace hullcap
