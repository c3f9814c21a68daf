// hullcap-track-take: runs the tracker on a studio take written with --masks,
// carving the true silhouettes and using the true skin masks, and scores it
// against truth.jsonl. Isolates the tracker's error from the segmentation's.
// Usage: hullcap-track-take --take DIR [--grid N] [--frames N] [--skip N]
//        [--poses FILE] [--set name=value ...]
#include "actors/carving/carver.hpp"
#include "actors/tracking/tracker.hpp"
#include "actors/tracking/tracker_options.hpp"
#include "actors/visibility/visibility.hpp"
#include "runtime/core/error.hpp"
#include "runtime/poses/evaluation.hpp"
#include "runtime/take/take.hpp"

#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

namespace hullcap {
namespace {

double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

int run(const std::string& take_dir, int grid_n, int max_frames, int skip,
        const std::string& poses_file, const std::vector<std::string>& sets, bool hull,
        bool verbose) {
  TakeReader take(take_dir);
  if (!take.has_masks()) throw Error(take_dir + ": take has no masks/ (write it with --masks)");
  if (!take.has_truth()) throw Error(take_dir + ": take has no truth.jsonl");
  TrackerOptions topt;
  topt.use_hull = hull;
  topt.fps = take.info().fps;
  for (const std::string& s : sets) set_tracker_option(topt, s);
  Tracker tracker(topt);
  CarveOptions copt;
  copt.grid = GridSpec::default_volume(grid_n);
  auto made_carver = Carver::create(copt);
  std::unique_ptr<Carver> carver = std::move(made_carver.value());
  auto made_vis = Visibility::create(VisibilityOptions{});
  std::unique_ptr<Visibility> vis = std::move(made_vis.value());
  const int n = max_frames > 0 ? std::min(max_frames, take.frames()) : take.frames();
  std::vector<TruthRecord> truth = take.read_truth();
  truth.resize(static_cast<std::size_t>(n));
  std::vector<PoseRecord> poses;
  std::vector<cv::Mat> sil(static_cast<std::size_t>(take.cameras()));
  std::vector<cv::Mat> skin(sil.size());
  Occupancy hull_occ;
  ReconstructionSets sets_out;
  double track_s = 0;
  double track_cpu_s = 0;
  std::vector<Eigen::Vector3d> centres;
  for (const Camera& c : take.rig().cameras) centres.push_back(c.centre());
  for (int f = 0; f < n; ++f) {
    for (int c = 0; c < take.cameras(); ++c) {
      take.read_masks(f, c, sil[static_cast<std::size_t>(c)], skin[static_cast<std::size_t>(c)]);
    }
    carver->carve(take.rig(), sil, hull_occ);
    vis->compute(take.rig(), hull_occ, skin, sets_out);
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = thread_cpu_s();
    const PoseResult r = tracker.update(
        TrackerInput{sets_out.grid, &sets_out.hull, sets_out.visible, sets_out.skin, f, centres});
    track_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    track_cpu_s += thread_cpu_s() - c0;
    PoseRecord p;
    p.frame = f;
    p.t = f / take.info().fps;
    p.state = r.state;
    p.has_joints = r.has_joints;
    p.joints = r.joints;
    p.tracked = r.tracked;
    poses.push_back(p);
    if (verbose) {
      std::fprintf(stderr, "frame %d: %s hands=%s b2f=(%+.2f %+.2f %+.2f) %s\n", f,
                   std::string(to_string(r.state)).c_str(), std::string(to_string(r.hands)).c_str(),
                   r.back_to_front.x(), r.back_to_front.y(), r.back_to_front.z(), r.reason);
    } else if (r.state != TrackState::kTracking) {
      std::fprintf(stderr, "frame %d: %s (%s)\n", f, std::string(to_string(r.state)).c_str(),
                   r.reason);
    }
  }
  if (!poses_file.empty()) {
    std::ofstream out(poses_file);
    for (const PoseRecord& p : poses) out << to_json_line(p) << '\n';
  }
  EvalOptions eo;
  eo.skip_frames = skip;
  const EvalReport rep = evaluate(truth, poses, eo, take_dir + "/truth.jsonl", "tracker");
  std::fputs(format_table(rep).c_str(), stdout);
  // Wall time per frame, then the CPU time of this thread (what the tracker
  // costs on a shared machine).
  std::printf("tracker_ms=%.3f tracker_cpu_ms=%.3f\n", 1000 * track_s / std::max(1, n),
              1000 * track_cpu_s / std::max(1, n));
  return 0;
}

}  // namespace
}  // namespace hullcap

int main(int argc, char** argv) {
  CLI::App app{"Tracker accuracy on a studio take carved from its true masks"};
  std::string take;
  int grid = 128;
  int frames = 0;
  int skip = 0;
  bool surface = false;
  bool verbose = false;
  std::string poses;
  std::vector<std::string> sets;
  app.add_option("--take", take, "studio take written with --masks")->required();
  app.add_option("--grid", grid, "voxels per axis")->capture_default_str();
  app.add_option("--frames", frames, "frames to process (0 = all)");
  app.add_option("--skip", skip, "frames excluded from the score at the start");
  app.add_option("--poses", poses, "also write poses.jsonl here");
  app.add_flag("--surface", surface, "active set = visible surface voxels (paper) not the hull");
  app.add_flag("--verbose", verbose, "print every frame's state, hands case and D_b2f to stderr");
  app.add_option("--set", sets, "tracker option name=value (ratios of L_stat)");
  CLI11_PARSE(app, argc, argv);
  try {
    return hullcap::run(take, grid, frames, skip, poses, sets, !surface, verbose);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hullcap-track-take: %s\n", e.what());
    return 1;
  }
}
