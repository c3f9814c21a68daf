// The built-in default input: the studio performing the shipped CMU clip in
// front of four virtual webcams, so `hullcap run` works with no camera.
#pragma once

#include "actors/studio/studio_source.hpp"

#include <memory>
#include <string>

namespace hullcap::cli {

struct BuiltinStudio {
  std::unique_ptr<StudioSource> source;
  std::string name;  // "studio:<clip file>"
};

// The studio with `hullcap studio`'s defaults (4 cameras, 640x480, 30 fps,
// the first 10 s of the built-in clip after the warm-up, seed 1).
// Throws hullcap::Error if the built-in clip is missing.
BuiltinStudio make_builtin_studio(int frames = -1);

}  // namespace hullcap::cli
