#include "pipelines/live/live.hpp"

#include "actors/tracking/body_json.hpp"
#include "runtime/core/clock.hpp"

#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include <fstream>
#include <thread>

namespace hullcap {

void LiveOptions::check() const {
  capture.check();
  if (out.empty()) throw Error("live: output folder is empty");
  if (frames < -1 || frames == 0) throw Error("live: frames must be -1 (all) or positive");
  if (max_in_flight < 1 || max_in_flight > 64) {
    throw Error(fmt::format("live: max_in_flight must be in 1..64, got {}", max_in_flight));
  }
  if (threads < 0 || threads > 256) {
    throw Error(fmt::format("live: threads must be in 0..256, got {}", threads));
  }
}

LiveResult run_live(const StudioSource& source, const LiveOptions& options) {
  options.check();
  const Rig& rig = source.rig();
  const int cams = rig.size();
  const int count =
      options.frames < 0 ? source.frames() : std::min(options.frames, source.frames());
  const double fps = source.fps();

  std::vector<std::vector<cv::Mat>> backgrounds(static_cast<std::size_t>(cams));
  for (int c = 0; c < cams; ++c) {
    cv::Mat bg;
    source.render_background(c, bg, 0);
    backgrounds[static_cast<std::size_t>(c)].push_back(bg);
  }
  CaptureOptions capture = options.capture;
  capture.tracking.fps = fps;
  CaptureChain chain(capture, rig, backgrounds);
  if (options.known_body) chain.restart_tracking(&*options.known_body);

  std::error_code ec;
  std::filesystem::create_directories(options.out, ec);
  if (ec)
    throw Error(
        fmt::format("{}: cannot create output folder: {}", options.out.string(), ec.message()));

  // Camera buffers: enough for every frame set that can be in the graph, in
  // the ring, and being filled.
  int max_w = 0, max_h = 0;
  for (const Camera& c : rig.cameras) {
    max_w = std::max(max_w, c.width);
    max_h = std::max(max_h, c.height);
  }
  flow::PipelineOptions popts;
  popts.max_in_flight = options.max_in_flight;
  popts.policy = flow::SourcePolicy::kLive;
  popts.ring_capacity = 4;
  popts.live_max_waiting = 1;
  popts.trace.max_records = options.trace_frames;
  popts.trace.cpu_time = true;  // stages of milliseconds: the clock reads are noise
  popts.threads = options.threads;
  PoolOptions pool_opts;
  pool_opts.name = "camera";
  pool_opts.block_bytes = static_cast<std::size_t>(max_w) * max_h * 3;
  pool_opts.block_count = static_cast<std::size_t>(cams) *
                          static_cast<std::size_t>(options.max_in_flight + popts.ring_capacity + 2);
  BufferPool pool(pool_opts);

  // Pre-rendered frames, when asked: the camera thread then only copies.
  std::vector<std::vector<cv::Mat>> rendered;
  if (options.prerender) {
    rendered.resize(static_cast<std::size_t>(count));
    for (int i = 0; i < count; ++i) {
      rendered[static_cast<std::size_t>(i)].resize(static_cast<std::size_t>(cams));
      source.render(i, rendered[static_cast<std::size_t>(i)]);
    }
  }

  flow::Pipeline pipe(popts);
  auto [feed, frames] = pipe.source<CameraFrames>("camera");
  auto poses = chain.wire(frames);

  std::ofstream poses_file(options.out / "poses.jsonl", std::ios::binary);
  if (!poses_file)
    throw Error(fmt::format("{}: cannot write", (options.out / "poses.jsonl").string()));
  std::vector<TruthRecord> truth;
  std::vector<PoseRecord> records;
  truth.reserve(static_cast<std::size_t>(count));
  records.reserve(static_cast<std::size_t>(count));
  LiveResult result;
  poses.sink("write", [&](const flow::FrameStatus& status, const PoseFrame* p) {
    PoseRecord rec;
    rec.frame = static_cast<int>(status.frame_id);
    rec.t = rec.frame / fps;
    if (p != nullptr) {
      rec.state = p->pose.state;
      rec.has_joints = p->pose.has_joints;
      rec.joints = p->pose.joints;
      rec.tracked = p->pose.tracked;
    } else {
      rec.state = TrackState::kLost;
      spdlog::warn("frame {}: {} failed: {}", status.frame_id, status.failed_stage, status.error);
    }
    poses_file << to_json_line(rec) << '\n';
    records.push_back(rec);
    truth.push_back(source.truth(rec.frame));
    ++result.posed;
    if (options.progress) options.progress(rec.frame + 1, count);
  });

  const double cpu0 = process_cpu_seconds();
  pipe.start();
  const std::int64_t t0 = monotonic_ns();
  std::thread camera([&] {
    const auto period_ns = static_cast<std::int64_t>(1e9 / fps);
    std::vector<cv::Mat> views(static_cast<std::size_t>(cams));
    for (int i = 0; i < count; ++i) {
      const std::int64_t due = t0 + i * period_ns;
      const std::int64_t now = monotonic_ns();
      if (now < due) {
        std::this_thread::sleep_for(
            std::chrono::nanoseconds(due - now));  // the camera's frame clock
      } else if (now - due > period_ns) {
        ++result.late_frames;
      }
      CameraFrames f;
      f.frame = i;
      f.t = i / fps;
      f.count = cams;
      f.owner.frame_id = static_cast<std::uint64_t>(i);
      f.owner.camera_count = cams;
      bool ok = true;
      for (int c = 0; c < cams && ok; ++c) {
        Image& img = f.owner.images[static_cast<std::size_t>(c)];
        img.buffer = pool.try_acquire();
        if (!img.buffer) {
          ok = false;
          break;
        }
        img.width = rig.cameras[static_cast<std::size_t>(c)].width;
        img.height = rig.cameras[static_cast<std::size_t>(c)].height;
        img.type = CV_8UC3;
        views[static_cast<std::size_t>(c)] =
            img.buffer.mutable_view(img.height, img.width, img.type);
      }
      if (!ok) {
        ++result.pool_misses;  // counted; the frame is lost at the camera, like a full driver queue
        continue;
      }
      if (options.prerender) {
        for (int c = 0; c < cams; ++c) {
          rendered[static_cast<std::size_t>(i)][static_cast<std::size_t>(c)].copyTo(
              views[static_cast<std::size_t>(c)]);
        }
      } else {
        source.render(i, views);
      }
      const std::int64_t captured = monotonic_ns();
      for (int c = 0; c < cams; ++c) {
        f.owner.capture_ns[static_cast<std::size_t>(c)] = captured;
        f.images[static_cast<std::size_t>(c)] = f.owner.images[static_cast<std::size_t>(c)].mat();
      }
      ++result.delivered;
      const auto r = feed.push(static_cast<std::uint64_t>(i), captured, std::move(f));
      if (r == flow::PushResult::kStopped) break;
    }
    pipe.stop();
  });
  camera.join();
  pipe.wait();
  result.seconds = static_cast<double>(monotonic_ns() - t0) * 1e-9;
  result.cpu_s = process_cpu_seconds() - cpu0;
  poses_file.close();

  result.summary = pipe.summary();
  result.source_drops = static_cast<int>(result.summary.drops);
  result.pool = pool.stats();
  if (!truth.empty()) result.eval = evaluate(truth, records, {}, "studio truth", "live poses");

  {
    std::ofstream tf(options.out / "trace.json", std::ios::binary);
    pipe.trace().write_chrome_trace(tf);
  }
  nlohmann::ordered_json s;
  s["mode"] = "live";
  s["fps_source"] = fps;
  s["delivered"] = result.delivered;
  s["posed"] = result.posed;
  s["source_drops"] = result.source_drops;
  s["pool_misses"] = result.pool_misses;
  s["late_frames"] = result.late_frames;
  s["seconds"] = result.seconds;
  s["prerender"] = options.prerender;
  s["carver"] = chain.carver_name();
  s["visibility"] = chain.visibility_name();
  if (options.known_body) s["known_body"] = to_json(*options.known_body);
  s["latency"] = to_json(result.summary);
  s["cpu"] = cpu_json(result.summary, result.cpu_s, result.posed);
  if (result.eval) {
    s["accuracy"] = {{"mpjpe_mm", result.eval->mpjpe_mm},
                     {"pck100", result.eval->pck100},
                     {"lost_frames", result.eval->lost_frames}};
  }
  std::ofstream sf(options.out / "summary.json", std::ios::binary);
  sf << s.dump(2) << '\n';
  return result;
}

}  // namespace hullcap
