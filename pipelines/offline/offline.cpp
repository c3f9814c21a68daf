#include "pipelines/offline/offline.hpp"

#include "actors/tracking/body_json.hpp"
#include "runtime/core/clock.hpp"
#include "runtime/take/take.hpp"

#include <spdlog/spdlog.h>
#include <tbb/parallel_for.h>
#include <nlohmann/json.hpp>

#include <atomic>
#include <fstream>
#include <thread>

namespace hullcap {

void OfflineOptions::check() const {
  capture.check();
  if (out.empty()) throw Error("offline: output folder is empty");
  if (max_in_flight < 1 || max_in_flight > 64) {
    throw Error(fmt::format("offline: max_in_flight must be in 1..64, got {}", max_in_flight));
  }
  if (threads < 0 || threads > 256) {
    throw Error(fmt::format("offline: threads must be in 0..256, got {}", threads));
  }
  if (first_frame < 0) throw Error("offline: first_frame must be >= 0");
  if (frames < -1 || frames == 0) throw Error("offline: frames must be -1 (all) or positive");
}

namespace {

// One line of tracker.jsonl (diagnostics, not a stable format).
std::string tracker_log_line(int frame, const PoseFrame* p) {
  if (p == nullptr) return fmt::format(R"({{"frame":{},"failed":true}})", frame);
  const PoseResult& r = p->pose;
  const auto v3 = [](const Eigen::Vector3d& v) {
    return fmt::format("[{:.4f},{:.4f},{:.4f}]", v.x(), v.y(), v.z());
  };
  return fmt::format(
      R"({{"frame":{},"state":"{}","reason":"{}","hands":"{}","b2f":{},"l2r":{},)"
      R"("facing_fix":{},"width_heading":{},"torso_spread":{:.3f},"face_b2f":{},"face_centroid":{},"arm_swap":{},"legs_split":{},"legs_reset":{},"legs_folded":{},"feet_planted":{},"feet_footprint":{},"warm_init":{},"head_it":{},"torso_it":{},"active":{},)"
      R"("stature":{:.4f},"shoulder_half":{:.4f},"shoulder_drop":{:.4f},"arm":{:.4f},"hand_to_elbow":{:.4f},"thigh":{:.4f},"calf":{:.4f},"pelvis_drop":{:.4f},"crotch_drop":{:.4f}}})",
      frame, to_string(r.state), r.reason, to_string(r.hands), v3(r.back_to_front),
      v3(r.left_to_right), r.facing_fix, r.width_heading, r.torso_spread, v3(r.face_b2f),
      r.face_centroid, r.arm_swap, r.legs_split, r.legs_reset, r.legs_folded, r.feet_planted,
      r.feet_footprint, r.warm_init, r.head_iterations, r.torso_iterations, r.active_voxels,
      r.body.stature, r.body.shoulder_half_width, r.body.shoulder_drop, r.body.arm,
      r.body.hand_to_elbow, r.body.thigh, r.body.calf, r.body.pelvis_drop, r.body.crotch_drop);
}

std::ofstream open_out(const std::filesystem::path& p) {
  std::ofstream f(p, std::ios::binary);
  if (!f) throw Error(fmt::format("{}: cannot write", p.string()));
  return f;
}

}  // namespace

ReplayInput replay_from_take(const std::filesystem::path& dir) {
  auto take = std::make_shared<const TakeReader>(dir);
  ReplayInput in;
  in.name = dir.string();
  in.rig = take->rig();
  in.fps = take->info().fps;
  in.frames = take->frames();
  in.backgrounds.resize(static_cast<std::size_t>(take->cameras()));
  for (int c = 0; c < take->cameras(); ++c) {
    in.backgrounds[static_cast<std::size_t>(c)].push_back(take->read_background(c));
  }
  in.read = [take](int frame, std::vector<cv::Mat>& images) {
    images.resize(static_cast<std::size_t>(take->cameras()));
    for (int c = 0; c < take->cameras(); ++c) {
      take->read_frame_into(frame, c, images[static_cast<std::size_t>(c)]);
    }
  };
  if (take->has_truth()) {
    in.truth = take->read_truth();
    in.truth_name = (dir / "truth.jsonl").string();
    if (static_cast<int>(in.truth.size()) != in.frames) {
      throw Error(fmt::format("{}: {} lines but take.json says {} frames", in.truth_name,
                              in.truth.size(), in.frames));
    }
  }
  return in;
}

ReplayInput replay_from_studio(const StudioSource& source, std::string name) {
  ReplayInput in;
  in.name = std::move(name);
  in.rig = source.rig();
  in.fps = source.fps();
  in.frames = source.frames();
  in.backgrounds.resize(static_cast<std::size_t>(source.cameras()));
  for (int c = 0; c < source.cameras(); ++c) {
    cv::Mat bg;
    source.render_background(c, bg, 0);
    in.backgrounds[static_cast<std::size_t>(c)].push_back(bg);
  }
  in.read = [&source](int frame, std::vector<cv::Mat>& images) {
    images.resize(static_cast<std::size_t>(source.cameras()));
    source.render(frame, images);
  };
  in.truth.reserve(static_cast<std::size_t>(in.frames));
  for (int i = 0; i < in.frames; ++i) in.truth.push_back(source.truth(i));
  in.truth_name = in.name + " truth";
  return in;
}

OfflineResult run_offline(const ReplayInput& input, const OfflineOptions& options) {
  options.check();
  const int first = options.first_frame;
  if (first >= input.frames) {
    throw Error(
        fmt::format("{}: first frame {} but it has {} frames", input.name, first, input.frames));
  }
  const int count =
      options.frames < 0 ? input.frames - first : std::min(options.frames, input.frames - first);
  const double fps = input.fps;
  const int cameras = input.rig.size();
  const auto& backgrounds = input.backgrounds;
  CaptureOptions capture = options.capture;
  capture.tracking.fps = fps;
  CaptureChain chain(capture, input.rig, backgrounds);

  std::error_code ec;
  std::filesystem::create_directories(options.out, ec);
  if (ec)
    throw Error(
        fmt::format("{}: cannot create output folder: {}", options.out.string(), ec.message()));

  OfflineResult result;
  result.carver = chain.carver_name();
  result.visibility = chain.visibility_name();

  // Decode first (unless streaming), so the pipeline's rate is its own.
  std::vector<std::vector<cv::Mat>> decoded;
  if (!options.stream) {
    const std::int64_t t0 = monotonic_ns();
    decoded.resize(static_cast<std::size_t>(count));
    tbb::parallel_for(0, count,
                      [&](int i) { input.read(first + i, decoded[static_cast<std::size_t>(i)]); });
    result.decode_s = static_cast<double>(monotonic_ns() - t0) * 1e-9;
  }

  flow::PipelineOptions popts;
  popts.max_in_flight = options.max_in_flight;
  popts.policy = flow::SourcePolicy::kReplay;
  popts.trace.max_records = options.trace_frames;
  popts.trace.cpu_time = true;  // stages of milliseconds: the clock reads are noise
  popts.threads = options.threads;

  // Feeds the frames to a pipeline wired from the chain, until the last one
  // or until stop is set; returns the process's CPU seconds meanwhile.
  const auto replay = [&](flow::Pipeline& pipe, flow::Feed<CameraFrames> feed,
                          const std::atomic<bool>* stop) {
    const double cpu0 = process_cpu_seconds();
    pipe.start();
    std::exception_ptr producer_error;
    std::thread producer([&] {
      try {
        std::vector<cv::Mat> row;
        for (int i = 0; i < count && (stop == nullptr || !stop->load()); ++i) {
          CameraFrames f;
          f.frame = first + i;
          f.t = f.frame / fps;
          f.count = cameras;
          if (options.stream) {
            row.clear();  // fresh buffers: the previous frame's images are still in flight
            input.read(first + i, row);
          }
          const auto& images = options.stream ? row : decoded[static_cast<std::size_t>(i)];
          for (int c = 0; c < cameras; ++c) {
            f.images[static_cast<std::size_t>(c)] = images[static_cast<std::size_t>(c)];
          }
          if (feed.push(static_cast<std::uint64_t>(f.frame), monotonic_ns(), std::move(f)) ==
              flow::PushResult::kStopped) {
            break;
          }
        }
      } catch (...) {
        producer_error = std::current_exception();
      }
      pipe.stop();
    });
    producer.join();
    pipe.wait();
    const double cpu = process_cpu_seconds() - cpu0;
    if (producer_error) std::rethrow_exception(producer_error);
    return cpu;
  };

  // The body pass: the frames up to the first track whose body is measured
  // over all its refine frames (or the whole take, keeping the body measured
  // over the most frames), so that the replay below starts every track with
  // it rather than with the fixed ratios.
  if (options.known_body) {
    chain.restart_tracking(&*options.known_body);
  } else if (options.body_pass) {
    flow::Pipeline pipe(popts);
    auto [feed, frames] = pipe.source<CameraFrames>("take");
    auto poses = chain.wire(frames);
    std::atomic<bool> stop{false};
    const int full = capture.tracking.refine_frames;
    poses.sink("body", [&](const flow::FrameStatus&, const PoseFrame* p) {
      ++result.body_pass_frames;
      if (p == nullptr || p->pose.state != TrackState::kTracking) return;
      // The latest body among those measured over the most frames: a body
      // whose refine frames are over may still be waiting for its shoulders'
      // hung widths (shoulder_hung_wait_frames).
      if (p->pose.body_frames >= result.body_frames) {
        result.body_frames = p->pose.body_frames;
        result.body = p->pose.body;
      }
      if (result.body_frames >= full && p->pose.body_final) stop.store(true);
    });
    result.body_pass_cpu_s = replay(pipe, feed, &stop);
    result.body_pass_s = pipe.summary().seconds;
    // The replay starts afresh whatever the pass left (a track in progress).
    chain.restart_tracking(result.body ? &*result.body : nullptr);
  }

  flow::Pipeline pipe(popts);
  auto [feed, frames] = pipe.source<CameraFrames>("take");
  auto poses = chain.wire(frames);

  std::ofstream poses_file = open_out(options.out / "poses.jsonl");
  std::ofstream log_file;
  if (options.tracker_log) log_file = open_out(options.out / "tracker.jsonl");
  int done = 0;
  poses.sink("write", [&](const flow::FrameStatus& status, const PoseFrame* p) {
    PoseRecord rec;
    rec.frame = static_cast<int>(status.frame_id);
    rec.t = rec.frame / fps;
    if (p != nullptr) {
      rec.state = p->pose.state;
      rec.has_joints = p->pose.has_joints;
      rec.joints = p->pose.joints;
      rec.tracked = p->pose.tracked;
      switch (p->pose.state) {
        case TrackState::kTracking:
          ++result.tracking_frames;
          break;
        case TrackState::kLost:
          ++result.lost_frames;
          break;
        case TrackState::kInit:
          ++result.init_frames;
          break;
      }
    } else {
      // A stage failed on this frame: the record says so, nothing is guessed.
      rec.state = TrackState::kLost;
      ++result.failed_frames;
      spdlog::warn("frame {}: {} failed: {}", status.frame_id, status.failed_stage, status.error);
    }
    poses_file << to_json_line(rec) << '\n';
    if (options.tracker_log) log_file << tracker_log_line(rec.frame, p) << '\n';
    ++done;
    if (options.progress) options.progress(done, count);
  });

  result.cpu_s = replay(pipe, feed, nullptr);
  poses_file.close();
  if (!poses_file)
    throw Error(fmt::format("{}: write failed", (options.out / "poses.jsonl").string()));

  result.summary = pipe.summary();
  result.frames = done;
  result.pipeline_s = result.summary.seconds;
  result.fps = result.summary.fps;
  // With the body pass's time counted too (reported apart, as decoding is).
  result.fps_overall = result.pipeline_s + result.body_pass_s > 0
                           ? done / (result.pipeline_s + result.body_pass_s)
                           : result.fps;

  {
    std::ofstream trace_file = open_out(options.out / "trace.json");
    pipe.trace().write_chrome_trace(trace_file);
  }

  nlohmann::ordered_json summary;
  summary["input"] = input.name;
  summary["frames"] = result.frames;
  summary["fps"] = result.fps;
  summary["pipeline_s"] = result.pipeline_s;
  summary["decode_s"] = result.decode_s;
  summary["stream"] = options.stream;
  summary["cameras"] = cameras;
  summary["grid"] = {capture.carving.grid.nx, capture.carving.grid.ny, capture.carving.grid.nz};
  summary["carver"] = result.carver;
  summary["visibility"] = result.visibility;
  summary["states"] = {{"tracking", result.tracking_frames},
                       {"lost", result.lost_frames},
                       {"init", result.init_frames},
                       {"failed", result.failed_frames}};
  summary["latency"] = to_json(result.summary);
  summary["cpu"] = cpu_json(result.summary, result.cpu_s, result.frames);
  if (options.known_body) {
    summary["known_body"] = to_json(*options.known_body);
  } else if (options.body_pass) {
    nlohmann::ordered_json bp;
    bp["frames"] = result.body_pass_frames;
    bp["seconds"] = result.body_pass_s;
    bp["cpu_s"] = result.body_pass_cpu_s;
    bp["fps_overall"] = result.fps_overall;
    bp["body_frames"] = result.body_frames;
    if (result.body) {
      bp["body"] = to_json(*result.body);
    } else {
      bp["body"] = nullptr;
    }
    summary["body_pass"] = bp;
  }

  if (!input.truth.empty()) {
    std::vector<TruthRecord> window(input.truth.begin() + first,
                                    input.truth.begin() + first + count);
    const auto recs = read_poses(options.out / "poses.jsonl");
    result.eval =
        evaluate(window, recs, {}, input.truth_name, (options.out / "poses.jsonl").string());
    nlohmann::ordered_json acc;
    acc["mpjpe_mm"] = result.eval->mpjpe_mm;
    acc["pck50"] = result.eval->pck50;
    acc["pck100"] = result.eval->pck100;
    acc["lost_frames"] = result.eval->lost_frames;
    acc["longest_lost_s"] = result.eval->longest_lost_s;
    nlohmann::ordered_json per = nlohmann::ordered_json::object();
    for (int j = 0; j < kNumJoints; ++j) {
      per[std::string(kJointNames[static_cast<std::size_t>(j)])] =
          result.eval->joints[static_cast<std::size_t>(j)].mpjpe_mm;
    }
    acc["joint_mpjpe_mm"] = per;
    summary["accuracy"] = acc;
  }
  std::ofstream sf = open_out(options.out / "summary.json");
  sf << summary.dump(2) << '\n';
  return result;
}

}  // namespace hullcap
