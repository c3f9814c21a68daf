// `hullcap bench carve`: reconstructions per second of a carving backend on a
// standing person's synthetic silhouettes, with gold's rate from the same run.
#include "actors/carving/carver.hpp"
#include "actors/carving/cpu_carver.hpp"
#include "actors/carving/synthetic.hpp"
#include "actors/visibility/visibility.hpp"
#include "runtime/core/clock.hpp"
#include "tools/hullcap/command.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <memory>
#include <string>
#include <thread>
#include <vector>

namespace hullcap {
namespace {

struct BenchCarveArgs {
  int grid = 128;
  int cameras = 4;
  std::string size = "640x480";
  std::string backend = "cpu";
  double seconds = 2.0;
  double gold_seconds = 1.0;
  int threads = 0;
  bool distortion = false;
  bool visibility = false;
  int parallel_frames = 1;
};

// Runs fn repeatedly for at least `seconds` (and at least twice); returns runs/s.
template <typename Fn>
double rate(double seconds, Fn&& fn) {
  fn();  // warm-up: allocations, TBB threads
  const std::int64_t start = monotonic_ns();
  std::int64_t runs = 0;
  std::int64_t now = start;
  do {
    fn();
    ++runs;
    now = monotonic_ns();
  } while (runs < 2 || static_cast<double>(now - start) < seconds * 1e9);
  return static_cast<double>(runs) / (static_cast<double>(now - start) * 1e-9);
}

int run_bench(const BenchCarveArgs& a) {
  int w = 0, h = 0;
  if (std::sscanf(a.size.c_str(), "%dx%d", &w, &h) != 2 || w <= 0 || h <= 0) {
    throw Error(fmt::format("--size '{}': expected WIDTHxHEIGHT, e.g. 640x480", a.size));
  }
  if (a.cameras < 1) throw Error("--cameras must be at least 1");
  if (a.seconds <= 0) throw Error("--seconds must be positive");
  RingRigOptions ro;
  ro.cameras = a.cameras;
  ro.width = w;
  ro.height = h;
  if (a.distortion) {
    ro.k1 = -0.2;
    ro.k2 = 0.05;
  }
  const Rig rig = ring_rig(ro);
  const auto masks = render_capsule_masks(rig, standing_person());
  CarveOptions o;
  o.grid = GridSpec::default_volume(a.grid);
  o.threads = a.threads;
  o.backend = parse_carve_backend(a.backend);
  auto created = Carver::create(o);
  if (!created.ok()) throw Error(created.error());
  auto carver = std::move(created.value());
  Occupancy hull;
  double r = 0;
  if (a.parallel_frames <= 1) {
    r = rate(a.seconds, [&] { carver->carve(rig, masks, hull); });
  } else {
    // Several frames in flight, one single-threaded carver each, as the
    // pipeline runs a stateless stage: aggregate throughput.
    CarveOptions single = o;
    single.threads = 1;
    std::vector<std::unique_ptr<Carver>> carvers;
    for (int i = 0; i < a.parallel_frames; ++i) {
      carvers.push_back(std::move(Carver::create(single).value()));
    }
    carver->carve(rig, masks, hull);
    std::vector<double> rates(carvers.size());
    std::vector<std::thread> workers;
    for (std::size_t i = 0; i < carvers.size(); ++i) {
      workers.emplace_back([&, i] {
        Occupancy mine;
        rates[i] = rate(a.seconds, [&] { carvers[i]->carve(rig, masks, mine); });
      });
    }
    for (auto& t : workers) t.join();
    for (double x : rates) r += x;
  }
  fmt::print("backend={} grid={}^3 cameras={} size={}x{} distortion={} occupied={}\n",
             carver->name(), a.grid, a.cameras, w, h, a.distortion ? "yes" : "no", hull.count());
  fmt::print("{}: {:.1f} reconstructions/s ({:.3f} ms each){}\n", carver->name(), r, 1e3 / r,
             a.parallel_frames > 1 ? fmt::format(", {} frames in flight on single-threaded carvers",
                                                 a.parallel_frames)
                                   : std::string());
  if (const auto* cpu = dynamic_cast<const CpuCarver*>(carver.get())) {
    const CpuCarver::Stats st = cpu->last_stats();
    fmt::print("cpu kernel: {}; octree nodes {}, leaf centre tests {}, exact (gold) tests {}\n",
               cpu->kernel() == CpuKernel::kAvx2 ? "avx2" : "portable", st.nodes, st.leaf_tests,
               st.exact_tests);
  }
  if (o.backend != CarveBackend::kGold && a.gold_seconds > 0) {
    CarveOptions go = o;
    go.backend = CarveBackend::kGold;
    auto gold = std::move(Carver::create(go).value());
    Occupancy want;
    const double gr = rate(a.gold_seconds, [&] { gold->carve(rig, masks, want); });
    fmt::print("gold: {:.1f} reconstructions/s; {} / gold = {:.1f}x; identical to gold: {}\n", gr,
               carver->name(), r / gr, want == hull ? "yes" : "no");
  }
  if (a.visibility) {
    VisibilityOptions vo;
    vo.threads = a.threads;
    auto vis = std::move(Visibility::create(vo).value());
    ReconstructionSets sets;
    const double vr = rate(a.seconds, [&] { vis->compute(rig, hull, masks, sets); });
    fmt::print("visibility+skin: {:.3f} ms per frame set (surface {}, visible {}, skin {})\n",
               1e3 / vr, sets.surface.size(), sets.visible.size(), sets.skin.size());
  }
  fmt::print("reconstructions_per_s={:.1f}\n", r);
  return 0;
}

}  // namespace
}  // namespace hullcap

HULLCAP_COMMAND("bench carve",
                "voxel carving rate on a standing person's synthetic silhouettes (and gold's)",
                [](CLI::App& app) -> hullcap::cli::Runner {
                  auto a = std::make_shared<hullcap::BenchCarveArgs>();
                  app.add_option("--grid", a->grid, "voxels per axis (N^3 over 2 x 2 x 2.2 m)")
                      ->check(CLI::Range(4, 1024));
                  app.add_option("--cameras", a->cameras, "number of cameras in a ring")
                      ->check(CLI::Range(1, 32));
                  app.add_option("--size", a->size, "image size WIDTHxHEIGHT");
                  app.add_option("--backend", a->backend, "cpu, egl or gold")
                      ->check(CLI::IsMember({"cpu", "egl", "gold"}));
                  app.add_option("--seconds", a->seconds, "measuring time per backend, s");
                  app.add_option("--gold-seconds", a->gold_seconds,
                                 "measuring time of the gold reference, s (0 = skip gold)");
                  app.add_option("--threads", a->threads, "worker threads (0 = TBB default)");
                  app.add_flag("--distortion", a->distortion, "cameras with lens distortion");
                  app.add_option("--parallel-frames", a->parallel_frames,
                                 "frames carved at once, one single-threaded carver each")
                      ->check(CLI::Range(1, 64));
                  app.add_flag("--visibility", a->visibility,
                               "also time visibility + skin voxels on the hull");
                  return [a] { return hullcap::run_bench(*a); };
                });
