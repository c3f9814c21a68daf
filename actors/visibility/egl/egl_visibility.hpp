// The paper's item buffer on the GPU: each surface voxel is drawn into every
// camera's view as the same square footprint the CPU backend splats (side
// footprint_scale x the projected voxel diagonal, covering every item-buffer
// pixel it touches), carrying its id, with a 32-bit float depth test; the ids
// left in the buffer are the voxels the camera sees.
// Agreement with CpuVisibility: the same footprints and tie rule (nearer, then
// lower id); only float rounding of depth and footprint edges differs, so the
// per-camera sets overlap by a Jaccard index >= kEglVisibilityMinJaccard
// (tests check it; typically identical).
// Threading: the GL context is created in the constructor on the calling
// thread; compute() must run on that thread (ContractError otherwise).
#pragma once

#include "actors/visibility/visibility.hpp"
#include "runtime/gl/egl_context.hpp"

#include <memory>

namespace hullcap {

inline constexpr double kEglVisibilityMinJaccard = 0.99;

// The kEgl backend of Visibility::create: an error message, never a throw or
// crash, when EGL or a usable GL context is unavailable.
Expected<std::unique_ptr<Visibility>> create_egl_visibility(const VisibilityOptions& options);
Expected<std::unique_ptr<Visibility>> create_egl_visibility(const VisibilityOptions& options,
                                                            const gl::EglContextOptions& context);

}  // namespace hullcap
