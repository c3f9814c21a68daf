#include "actors/studio/rig.hpp"
#include "actors/tracking/body_json.hpp"
#include "pipelines/live/live.hpp"
#include "pipelines/offline/offline.hpp"
#include "runtime/motion/motion.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>

namespace hullcap {
namespace {

std::string slurp(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// A small studio: 4 cameras at 320x240, the built-in clip's first frames.
StudioSource small_studio(int frames) {
  MotionOptions mo;
  mo.frames = frames;
  RigOptions ro;
  ro.cameras = 4;
  ro.width = 320;
  ro.height = 240;
  return StudioSource(load_motion(mo), make_rig(ro), StudioOptions{});
}

CaptureOptions small_capture() {
  CaptureOptions c;
  c.carving.grid = GridSpec::default_volume(64);
  return c;
}

std::filesystem::path temp_dir(const std::string& name) {
  auto d = std::filesystem::temp_directory_path() / ("hullcap_pipelines_" + name);
  std::filesystem::remove_all(d);
  return d;
}

TEST(OfflinePipeline, WritesOnePoseLinePerFrameAndIsDeterministic) {
  const StudioSource studio = small_studio(24);
  const ReplayInput input = replay_from_studio(studio, "studio:test");
  OfflineOptions opt;
  opt.capture = small_capture();
  opt.out = temp_dir("a");
  const OfflineResult a = run_offline(input, opt);
  EXPECT_EQ(a.frames, 24);
  EXPECT_EQ(a.failed_frames, 0);
  ASSERT_TRUE(a.eval.has_value());
  const auto poses = read_poses(opt.out / "poses.jsonl");
  ASSERT_EQ(poses.size(), 24U);
  for (int i = 0; i < 24; ++i) EXPECT_EQ(poses[static_cast<std::size_t>(i)].frame, i);
  // Every frame has a state (tracker quality is measured by the accuracy
  // report, not here).
  EXPECT_EQ(a.tracking_frames + a.lost_frames + a.init_frames, 24);
  EXPECT_TRUE(std::filesystem::exists(opt.out / "trace.json"));
  EXPECT_TRUE(std::filesystem::exists(opt.out / "summary.json"));

  // Same input, different parallelism and in-flight bound: identical bytes.
  OfflineOptions opt2 = opt;
  opt2.out = temp_dir("b");
  opt2.capture.parallel_frames = 1;
  opt2.max_in_flight = 2;
  opt2.stream = true;
  (void)run_offline(input, opt2);
  EXPECT_EQ(slurp(opt.out / "poses.jsonl"), slurp(opt2.out / "poses.jsonl"));
}

TEST(OfflinePipeline, BodyPassStartsTheReplayWithTheMeasuredBody) {
  const StudioSource studio = small_studio(40);
  const ReplayInput input = replay_from_studio(studio, "studio:test");
  OfflineOptions opt;
  opt.capture = small_capture();
  opt.capture.tracking.refine_frames = 10;
  opt.out = temp_dir("body");
  opt.tracker_log = true;
  const OfflineResult r = run_offline(input, opt);
  ASSERT_GT(r.tracking_frames, 12) << "the clip's start is tracked";
  ASSERT_EQ(r.body_frames, 10);
  ASSERT_TRUE(r.body.has_value());
  EXPECT_GT(r.body_pass_frames, 10);
  EXPECT_LE(r.body_pass_frames, 40);
  // The replay's first tracked frame already has that body.
  std::ifstream log(opt.out / "tracker.jsonl");
  std::string line;
  nlohmann::json first;
  while (std::getline(log, line)) {
    const auto j = nlohmann::json::parse(line);
    if (j.value("state", "") == "tracking") {
      first = j;
      break;
    }
  }
  ASSERT_FALSE(first.is_null());
  EXPECT_TRUE(first["warm_init"].get<bool>());
  EXPECT_NEAR(first["stature"].get<double>(), r.body->stature, 1e-4);
  EXPECT_NEAR(first["shoulder_half"].get<double>(), r.body->shoulder_half_width, 1e-4);
  EXPECT_NEAR(first["arm"].get<double>(), r.body->arm, 1e-4);
  const auto summary = nlohmann::json::parse(slurp(opt.out / "summary.json"));
  EXPECT_EQ(summary["body_pass"]["body_frames"].get<int>(), 10);
  EXPECT_NEAR(summary["body_pass"]["body"]["arm"].get<double>(), r.body->arm, 1e-9);

  // That body handed to another replay (hullcap run --body): no body pass,
  // and the same poses.
  OfflineOptions known = opt;
  known.out = temp_dir("known");
  known.known_body = read_body_file(opt.out / "summary.json");
  const OfflineResult k = run_offline(input, known);
  EXPECT_EQ(k.body_pass_frames, 0);
  EXPECT_EQ(slurp(known.out / "poses.jsonl"), slurp(opt.out / "poses.jsonl"));
  const auto ks = nlohmann::json::parse(slurp(known.out / "summary.json"));
  EXPECT_FALSE(ks.contains("body_pass"));
  EXPECT_NEAR(ks["known_body"]["arm"].get<double>(), r.body->arm, 1e-12);

  // Off: the replay measures as a live run does, from the fixed ratios.
  OfflineOptions off = opt;
  off.body_pass = false;
  off.out = temp_dir("nobody");
  const OfflineResult n = run_offline(input, off);
  EXPECT_EQ(n.body_pass_frames, 0);
  EXPECT_FALSE(n.body.has_value());
  EXPECT_FALSE(nlohmann::json::parse(slurp(off.out / "summary.json")).contains("body_pass"));
}

TEST(OfflinePipeline, StageFailureIsContainedAndRecorded) {
  const StudioSource studio = small_studio(6);
  ReplayInput input = replay_from_studio(studio, "studio:test");
  // Frame 3 arrives with a camera image of the wrong size: segmentation
  // throws for that frame only.
  auto read = input.read;
  input.read = [read](int frame, std::vector<cv::Mat>& images) {
    read(frame, images);
    if (frame == 3) images[1] = cv::Mat(10, 10, CV_8UC3, cv::Scalar(0, 0, 0));
  };
  OfflineOptions opt;
  opt.capture = small_capture();
  opt.out = temp_dir("fail");
  const OfflineResult r = run_offline(input, opt);
  EXPECT_EQ(r.frames, 6);
  EXPECT_EQ(r.failed_frames, 1);
  EXPECT_EQ(r.summary.errors, 1U);
  const auto poses = read_poses(opt.out / "poses.jsonl");
  ASSERT_EQ(poses.size(), 6U);
  EXPECT_EQ(poses[3].state, TrackState::kLost);
  EXPECT_FALSE(poses[3].has_joints);
}

TEST(OfflinePipeline, BadOptionsAndInputsGiveClearErrors) {
  const StudioSource studio = small_studio(4);
  const ReplayInput input = replay_from_studio(studio, "studio:test");
  OfflineOptions opt;
  opt.capture = small_capture();
  opt.out = temp_dir("bad");
  opt.first_frame = 10;
  EXPECT_THROW((void)run_offline(input, opt), Error);
  opt.first_frame = 0;
  opt.max_in_flight = 0;
  EXPECT_THROW((void)run_offline(input, opt), Error);
  EXPECT_THROW((void)replay_from_take("/nonexistent/take"), Error);
}

TEST(LivePipeline, RunsInRealTimeAndAccountsForEveryFrame) {
  const StudioSource studio = small_studio(30);
  LiveOptions opt;
  opt.capture = small_capture();
  opt.out = temp_dir("live");
  const LiveResult r = run_live(studio, opt);
  // Every frame the camera produced is either posed or counted as dropped.
  EXPECT_EQ(r.delivered + r.pool_misses, 30);
  EXPECT_EQ(r.posed + r.source_drops, r.delivered);
  EXPECT_GE(r.seconds, 29.0 / 30.0);  // paced by the camera clock
  EXPECT_EQ(read_poses(opt.out / "poses.jsonl").size(), static_cast<std::size_t>(r.posed));
  EXPECT_EQ(r.pool.in_use, 0U);  // every camera buffer went back to its pool
}

TEST(LivePipeline, StartsTracksWithAKnownBody) {
  const StudioSource studio = small_studio(40);
  const ReplayInput input = replay_from_studio(studio, "studio:test");
  OfflineOptions measure;
  measure.capture = small_capture();
  measure.capture.tracking.refine_frames = 10;
  measure.out = temp_dir("live_measure");
  const OfflineResult m = run_offline(input, measure);
  ASSERT_TRUE(m.body.has_value());
  LiveOptions opt;
  opt.capture = small_capture();
  opt.out = temp_dir("live_known");
  opt.known_body = read_body_file(measure.out / "summary.json");
  const LiveResult r = run_live(studio, opt);
  EXPECT_EQ(r.posed + r.source_drops, r.delivered);
  const auto s = nlohmann::json::parse(slurp(opt.out / "summary.json"));
  ASSERT_TRUE(s.contains("known_body"));
  EXPECT_NEAR(s["known_body"]["stature"].get<double>(), m.body->stature, 1e-12);
}

// Steady state allocates no masks: the segmenter writes into pooled blocks,
// which stay alive with the frame through carving and return afterwards.
TEST(CaptureChain, MasksLiveInPooledBlocks) {
  const StudioSource studio = small_studio(3);
  const int n = studio.cameras();
  std::vector<std::vector<cv::Mat>> backgrounds(static_cast<std::size_t>(n));
  for (int c = 0; c < n; ++c) {
    backgrounds[static_cast<std::size_t>(c)].resize(1);
    studio.render_background(c, backgrounds[static_cast<std::size_t>(c)][0]);
  }
  CaptureChain chain(small_capture(), studio.rig(), backgrounds);
  CameraFrames frames;
  frames.count = n;
  std::vector<cv::Mat> images(static_cast<std::size_t>(n));
  studio.render(2, images);
  for (int c = 0; c < n; ++c)
    frames.images[static_cast<std::size_t>(c)] = images[static_cast<std::size_t>(c)];
  const PoolStats before = chain.mask_pool_stats();
  {
    MaskFrame masks = chain.segment(frames);
    ASSERT_EQ(masks.mask_blocks.size(), static_cast<std::size_t>(2 * n));
    for (int c = 0; c < n; ++c) {
      const auto i = static_cast<std::size_t>(c);
      EXPECT_EQ(static_cast<const void*>(masks.silhouettes[i].data),
                static_cast<const void*>(masks.mask_blocks[2 * i].data()));
      EXPECT_EQ(static_cast<const void*>(masks.skins[i].data),
                static_cast<const void*>(masks.mask_blocks[2 * i + 1].data()));
      EXPECT_GT(cv::countNonZero(masks.silhouettes[i]), 0) << "camera " << c;
    }
    HullFrame hull = chain.carve(masks);
    EXPECT_GT(hull.hull.count(), 0u);
    EXPECT_EQ(chain.mask_pool_stats().in_use, static_cast<std::size_t>(2 * n));
  }
  const PoolStats after = chain.mask_pool_stats();
  EXPECT_EQ(after.in_use, 0u);
  EXPECT_EQ(after.exhausted, before.exhausted);
  EXPECT_EQ(after.acquired - before.acquired, static_cast<std::uint64_t>(2 * n));
}

}  // namespace
}  // namespace hullcap
