#include "actors/carving/cpu_carver.hpp"

#include "actors/carving/carve_kernel.hpp"
#include "actors/carving/gold_carver.hpp"
#include "actors/carving/mask_tiles.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>

namespace hullcap {

namespace {

using carve_kernel::CamParams;

// Side of the leaf blocks (carve_kernel.inl).
constexpr int kLeaf = 4;

CamParams make_params(const Camera& cam, const GridSpec& grid) {
  CamParams p{};
  const Eigen::Vector3d o = cam.R * grid.centre(0, 0, 0) + cam.t;
  const Eigen::Vector3d vs = grid.voxel_size();
  const Eigen::Vector3d sx = cam.R.col(0) * vs.x(), sy = cam.R.col(1) * vs.y(),
                        sz = cam.R.col(2) * vs.z();
  for (int i = 0; i < 3; ++i) {
    const auto k = static_cast<std::size_t>(i);
    p.origin[k] = o(i);
    p.step_x[k] = sx(i);
    p.step_y[k] = sy(i);
    p.step_z[k] = sz(i);
  }
  p.fx = cam.K(0, 0);
  p.skew = cam.K(0, 1);
  p.cx = cam.K(0, 2);
  p.fy = cam.K(1, 1);
  p.cy = cam.K(1, 2);
  p.k1 = cam.dist[0];
  p.k2 = cam.dist[1];
  p.p1 = cam.dist[2];
  p.p2 = cam.dist[3];
  p.k3 = cam.dist[4];
  p.distorted = cam.has_distortion();
  p.width = cam.width;
  p.height = cam.height;
  const auto hom = [&](const std::array<double, 3>& c) {
    return std::array<double, 3>{p.fx * c[0] + p.skew * c[1] + (p.cx + 0.5) * c[2],
                                 p.fy * c[1] + (p.cy + 0.5) * c[2], c[2]};
  };
  p.hom_origin = hom(p.origin);
  p.hom_x = hom(p.step_x);
  p.hom_y = hom(p.step_y);
  p.hom_z = hom(p.step_z);
  for (std::size_t a = 0; a < 3; ++a) {
    for (std::size_t l = 0; l < 8; ++l) {
      p.hom_lanes[a][l] = static_cast<float>(static_cast<double>(l & 3U) * p.hom_x[a] +
                                             static_cast<double>(l >> 2U) * p.hom_y[a]);
    }
  }
  return p;
}

// What gold's arithmetic needs for the kernels' doubtful centres.
struct ExactContext {
  const Rig* rig;
  const std::vector<cv::Mat>* masks;
  const GridSpec* grid;
};

bool exact_test(const void* context, int camera, int x, int y, int z) {
  const auto& e = *static_cast<const ExactContext*>(context);
  const auto c = static_cast<std::size_t>(camera);
  return centre_in_mask(e.rig->cameras[c], (*e.masks)[c], e.grid->centre(x, y, z));
}

}  // namespace

struct CpuCarver::Impl {
  std::unique_ptr<tbb::task_arena> arena;
  std::vector<MaskTiles> tiles;
  std::vector<MaskTileView> views;
  std::vector<CamParams> params;
  std::atomic<std::int64_t> nodes{0};
  std::atomic<std::int64_t> leaf_tests{0};
  std::atomic<std::int64_t> exact_tests{0};
};

bool CpuCarver::avx2_available() {
#if defined(HULLCAP_CARVE_HAVE_AVX2)
  static const bool ok = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") &&
                         __builtin_cpu_supports("bmi2");
  return ok;
#else
  return false;
#endif
}

CpuCarver::CpuCarver(const CarveOptions& options, CpuKernel kernel)
    : options_(options), kernel_(kernel), impl_(std::make_unique<Impl>()) {
  options_.check();
  if (kernel_ == CpuKernel::kAuto) {
    kernel_ = avx2_available() ? CpuKernel::kAvx2 : CpuKernel::kPortable;
  }
  if (kernel_ == CpuKernel::kAvx2 && !avx2_available()) {
    throw Error("cpu carver: the AVX2 kernel was requested but this CPU or build lacks AVX2/FMA");
  }
  if (options_.threads > 1) impl_->arena = std::make_unique<tbb::task_arena>(options_.threads);
}

CpuCarver::~CpuCarver() = default;

CpuCarver::Stats CpuCarver::last_stats() const {
  return {impl_->nodes.load(), impl_->leaf_tests.load(), impl_->exact_tests.load()};
}

void CpuCarver::carve(const Rig& rig, const std::vector<cv::Mat>& masks, Occupancy& out) {
  check_carve_inputs(rig, masks);
  if (rig.size() > 32) {
    throw Error(fmt::format("cpu carver: at most 32 cameras supported, rig has {}", rig.size()));
  }
  const GridSpec& g = options_.grid;
  // On the TBB arena an occupancy of the same grid as the last frame is
  // zeroed in parallel with the mask summaries (below); otherwise here.
  const auto word_count = static_cast<std::size_t>((g.count() + 63) / 64);
  const bool zero_later =
      options_.threads != 1 && out.spec() == g && out.words().size() == word_count;
  if (!zero_later) out.reset(g);
  Impl& m = *impl_;
  const auto ncam = static_cast<std::size_t>(rig.size());
  m.tiles.resize(ncam);
  m.views.resize(ncam);
  m.params.resize(ncam);

  const int largest = std::max({g.nx, g.ny, g.nz});
  int root = kLeaf;
  while (root < largest) root *= 2;
  const ExactContext exact{&rig, &masks, &g};
  carve_kernel::Frame f;
  f.nx = g.nx;
  f.ny = g.ny;
  f.nz = g.nz;
  f.cameras = rig.size();
  f.params = m.params.data();
  f.tiles = m.views.data();
  f.exact = &exact_test;
  f.exact_context = &exact;
  f.words = out.words().data();
  // Octree roots: a 4x4x4 split of the root (fewer if the grid is small).
  // Work items: runs of roots along x covering whole 64-voxel occupancy
  // words (nx a multiple of 64: no two items share a word, no atomics), else
  // single roots (the words are OR-ed atomically anyway). One thread takes
  // them all in order, row after row.
  f.block = std::max(kLeaf, root / 4);
  f.bx = (g.nx + f.block - 1) / f.block;
  f.by = (g.ny + f.block - 1) / f.block;
  f.bz = (g.nz + f.block - 1) / f.block;
  f.run = g.nx % 64 == 0 ? std::min(f.bx, std::max(1, 64 / f.block)) : 1;
  const int items = f.items();
  const bool portable = kernel_ == CpuKernel::kPortable;
  const auto carve_items = portable ? &carve_kernel::portable::carve_items
#if defined(HULLCAP_CARVE_HAVE_AVX2)
                                    : &carve_kernel::avx2::carve_items;
#else
                                    : &carve_kernel::portable::carve_items;
#endif
  const auto prepare = [&](std::size_t i) {
    m.params[i] = make_params(rig.cameras[i], g);
    m.tiles[i].build(masks[i], portable);
    m.views[i] = m.tiles[i].view();
  };

  carve_kernel::Counters total;
  if (options_.threads == 1) {
    // One frame on this thread: no tasks, no atomics.
    for (std::size_t i = 0; i < ncam; ++i) prepare(i);
    f.atomic_words = false;
    carve_items(f, 0, items, total);
  } else {
    f.atomic_words = g.nx % 64 != 0;
    std::atomic<std::int64_t> nodes{0}, leaf_tests{0}, exact_tests{0};
    // Tasks: the cameras' mask summaries, then the occupancy's zeroing in
    // chunks of 32 K words (256 KB), if it was left to this step.
    constexpr std::size_t kZeroChunk = std::size_t{1} << 15;
    const std::size_t zero_tasks = zero_later ? (word_count + kZeroChunk - 1) / kZeroChunk : 0;
    std::uint64_t* words = out.words().data();
    auto run = [&] {
      tbb::parallel_for(std::size_t{0}, ncam + zero_tasks, [&](std::size_t i) {
        if (i < ncam) {
          prepare(i);
          return;
        }
        const std::size_t first = (i - ncam) * kZeroChunk;
        std::fill(words + first, words + std::min(word_count, first + kZeroChunk), 0);
      });
      // One traversal (its per-frame constants) per range of items.
      tbb::parallel_for(tbb::blocked_range<int>(0, items), [&](const tbb::blocked_range<int>& r) {
        carve_kernel::Counters c;
        carve_items(f, r.begin(), r.end(), c);
        nodes += c.nodes;
        leaf_tests += c.leaf_tests;
        exact_tests += c.exact_tests;
      });
    };
    if (m.arena) {
      m.arena->execute(run);
    } else {
      run();
    }
    total = {nodes.load(), leaf_tests.load(), exact_tests.load()};
  }
  m.nodes = total.nodes;
  m.leaf_tests = total.leaf_tests;
  m.exact_tests = total.exact_tests;
}

}  // namespace hullcap
