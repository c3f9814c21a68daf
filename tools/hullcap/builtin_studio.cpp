#include "tools/hullcap/builtin_studio.hpp"

#include "actors/studio/rig.hpp"
#include "runtime/core/error.hpp"
#include "runtime/motion/motion.hpp"

#include <filesystem>

namespace hullcap::cli {

BuiltinStudio make_builtin_studio(int frames) {
  MotionOptions mo;  // the whole built-in clip at 30 fps, after the warm-up pose
  mo.fps = 30;
  mo.frames = frames > 0 ? frames : -1;
  if (!std::filesystem::exists(default_motion_path())) {
    throw Error(fmt::format("the built-in clip {} is missing: reinstall hullcap or give --take",
                            default_motion_path().string()));
  }
  const MotionClip clip = load_motion(mo);
  RigOptions ro;  // 4 cameras, 640x480, seed 1
  StudioOptions so;
  so.check();
  BuiltinStudio b;
  b.source = std::make_unique<StudioSource>(clip, make_rig(ro), so);
  b.name = "studio:" + clip.source;
  return b;
}

}  // namespace hullcap::cli
