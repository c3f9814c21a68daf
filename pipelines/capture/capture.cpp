#include "pipelines/capture/capture.hpp"

#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <algorithm>

namespace hullcap {

void CaptureOptions::check() const {
  segmentation.check();
  carving.check();
  visibility.check();
  tracking.check();
  if (parallel_frames < 1 || parallel_frames > 64) {
    throw Error(fmt::format("capture: parallel_frames must be in 1..64, got {}", parallel_frames));
  }
}

DedicatedThread::DedicatedThread() {
  thread_ = std::thread([this] {
    std::unique_lock lock(mutex_);
    for (;;) {
      cv_.wait(lock, [this] { return quit_ || !jobs_.empty(); });
      if (jobs_.empty()) return;
      auto job = std::move(jobs_.front());
      jobs_.pop_front();
      lock.unlock();
      job();
      lock.lock();
    }
  });
}

DedicatedThread::~DedicatedThread() {
  {
    std::lock_guard lock(mutex_);
    quit_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

void DedicatedThread::run(const std::function<void()>& fn) {
  std::mutex done_mutex;
  std::condition_variable done_cv;
  bool done = false;
  std::exception_ptr error;
  {
    std::lock_guard lock(mutex_);
    jobs_.emplace_back([&] {
      try {
        fn();
      } catch (...) {
        error = std::current_exception();
      }
      std::lock_guard l(done_mutex);
      done = true;
      done_cv.notify_all();
    });
  }
  cv_.notify_all();
  std::unique_lock l(done_mutex);
  done_cv.wait(l, [&] { return done; });
  if (error) std::rethrow_exception(error);
}

CaptureChain::CaptureChain(const CaptureOptions& options, const Rig& rig,
                           const std::vector<std::vector<cv::Mat>>& backgrounds)
    : options_(options), rig_(rig), tracker_(options.tracking) {
  options_.check();
  for (const Camera& c : rig.cameras) camera_centres_.push_back(c.centre());
  if (static_cast<int>(backgrounds.size()) != rig.size()) {
    throw Error(fmt::format("capture: {} cameras in the rig but {} background sets", rig.size(),
                            backgrounds.size()));
  }
  if (rig.size() > FrameSet::kMaxCameras) {
    throw Error(fmt::format("capture: at most {} cameras, the rig has {}", FrameSet::kMaxCameras,
                            rig.size()));
  }
  const int n = options_.parallel_frames;
  // Segmentation loads the skin table once and shares it read-only.
  for (int i = 0; i < n; ++i) {
    segmenters_.add(std::make_unique<MaskSetSegmenter>(options_.segmentation, backgrounds, &rig_));
  }

  CarveOptions carve = options_.carving;
  if (carve.backend == CarveBackend::kEgl) {
    auto created = std::make_shared<Expected<std::unique_ptr<Carver>>>(
        Expected<std::unique_ptr<Carver>>::failure(""));
    gl_thread_ = std::make_unique<DedicatedThread>();
    gl_thread_->run([&] { *created = Carver::create(carve); });
    if (created->ok()) {
      carver_name_ = created->value()->name();
      carvers_.add(std::move(created->value()));
      carve_on_gl_ = true;
    } else {
      spdlog::warn("EGL carver unavailable ({}); using the CPU carver", created->error());
      carve.backend = CarveBackend::kCpu;
    }
  }
  if (!carve_on_gl_) {
    for (int i = 0; i < n; ++i) {
      auto c = Carver::create(carve);
      if (!c.ok()) throw Error(fmt::format("capture: carver: {}", c.error()));
      carver_name_ = c.value()->name();
      carvers_.add(std::move(c.value()));
    }
  }

  VisibilityOptions vis = options_.visibility;
  if (vis.backend == VisibilityBackend::kEgl) {
    if (!gl_thread_) gl_thread_ = std::make_unique<DedicatedThread>();
    Expected<std::unique_ptr<Visibility>> created =
        Expected<std::unique_ptr<Visibility>>::failure("");
    gl_thread_->run([&] { created = Visibility::create(vis); });
    if (created.ok()) {
      visibility_name_ = created.value()->name();
      visibilities_.add(std::move(created.value()));
      visibility_on_gl_ = true;
    } else {
      spdlog::warn("EGL visibility unavailable ({}); using the CPU", created.error());
      vis.backend = VisibilityBackend::kCpu;
    }
  }
  if (!visibility_on_gl_) {
    for (int i = 0; i < n; ++i) {
      auto v = Visibility::create(vis);
      if (!v.ok()) throw Error(fmt::format("capture: visibility: {}", v.error()));
      visibility_name_ = v.value()->name();
      visibilities_.add(std::move(v.value()));
    }
  }
  // Masks of every frame the chain can hold at once (each parallel stage's
  // frames and those waiting between stages), so steady state allocates none.
  std::size_t mask_bytes = 0;
  for (const Camera& cam : rig_.cameras) {
    mask_bytes = std::max(mask_bytes, static_cast<std::size_t>(cam.width) * cam.height);
  }
  PoolOptions po;
  po.name = "masks";
  po.block_bytes = std::max<std::size_t>(mask_bytes, 1);
  po.block_count = 2 * static_cast<std::size_t>(rig_.size()) *
                   static_cast<std::size_t>(3 * options_.parallel_frames + 2);
  mask_pool_ = std::make_unique<BufferPool>(po);
  warm_up(backgrounds);
}

void CaptureChain::acquire_masks(MaskSet& masks, std::vector<PooledBuffer>& blocks) {
  const auto n = static_cast<std::size_t>(rig_.size());
  masks.silhouettes.assign(n, cv::Mat());
  masks.skins.assign(n, cv::Mat());
  blocks.clear();
  for (std::size_t c = 0; c < n; ++c) {
    const Camera& cam = rig_.cameras[c];
    for (cv::Mat* m : {&masks.silhouettes[c], &masks.skins[c]}) {
      PooledBuffer b = mask_pool_->try_acquire();
      if (!b) continue;  // pool dry: the segmenter allocates this mask (counted)
      *m = b.mutable_view(cam.height, cam.width, CV_8UC1);
      blocks.push_back(std::move(b));
    }
  }
}

CaptureChain::~CaptureChain() = default;

void CaptureChain::warm_up(const std::vector<std::vector<cv::Mat>>& backgrounds) {
  // Start-up, before the first camera frame: every stage instance runs once on
  // a synthetic frame set, and the tracker allocates its grid scratch, so that the
  // first captured frame does not pay for first-touch allocation (measured on
  // a live run: segment 14 ms, visibility 10 ms, track 52 ms on frame 0 against
  // 4, 2 and 10 ms warm). The tracker keeps no state from this.
  tracker_.reserve(options_.carving.grid);
  // With background adaptation on, segmenting would change the model: skip.
  if (options_.segmentation.adaptation_rate > 0) return;
  // The negative of the empty scene: every pixel foreground, so segmentation
  // runs its clean-up and edge passes over whole images, the hull fills the
  // volume the cameras share and visibility fills its item buffers.
  CameraFrames frames;
  frames.count = rig_.size();
  for (std::size_t c = 0; c < backgrounds.size(); ++c) {
    if (backgrounds[c].empty()) return;
    cv::bitwise_not(backgrounds[c].front(), frames.images[c]);
  }
  // The chain's own steps, as a frame takes them. A pool hands its instances
  // out first in, first out: parallel_frames passes visit each one.
  for (int i = 0; i < options_.parallel_frames; ++i) (void)visibility(carve(segment(frames)));
}

MaskFrame CaptureChain::segment(const CameraFrames& in) {
  if (in.count != rig_.size()) {
    throw Error(fmt::format("frame {}: {} images for a rig of {} cameras", in.frame, in.count,
                            rig_.size()));
  }
  return segmenters_.with([&](MaskSetSegmenter& s) {
    std::vector<cv::Mat> frames(in.images.begin(), in.images.begin() + in.count);
    MaskSet masks;
    std::vector<PooledBuffer> blocks;
    acquire_masks(masks, blocks);
    s.segment(frames, masks);
    MaskFrame out;
    out.frame = in.frame;
    out.t = in.t;
    out.empty_cameras = masks.empty_count();
    out.covered_cameras = masks.covered_count();
    out.silhouettes = std::move(masks.silhouettes);
    out.skins = std::move(masks.skins);
    out.mask_blocks = std::move(blocks);
    return out;
  });
}

HullFrame CaptureChain::carve(const MaskFrame& in) {
  HullFrame out;
  out.frame = in.frame;
  out.t = in.t;
  out.skins = in.skins;
  out.mask_blocks = in.mask_blocks;
  out.empty_cameras = in.empty_cameras;
  carvers_.with([&](Carver& c) {
    if (carve_on_gl_) {
      gl_thread_->run([&] { c.carve(rig_, in.silhouettes, out.hull); });
    } else {
      c.carve(rig_, in.silhouettes, out.hull);
    }
    return 0;
  });
  return out;
}

SetsFrame CaptureChain::visibility(const HullFrame& in) {
  SetsFrame out;
  out.frame = in.frame;
  out.t = in.t;
  visibilities_.with([&](Visibility& v) {
    if (visibility_on_gl_) {
      gl_thread_->run([&] { v.compute(rig_, in.hull, in.skins, out.sets); });
    } else {
      v.compute(rig_, in.hull, in.skins, out.sets);
    }
    return 0;
  });
  return out;
}

PoseFrame CaptureChain::track(const SetsFrame& in) {
  TrackerInput input;
  input.grid = in.sets.grid;
  input.hull = &in.sets.hull;
  input.visible = in.sets.visible;
  input.skin = in.sets.skin;
  input.frame = in.frame;
  input.cameras = camera_centres_;
  PoseFrame out;
  out.t = in.t;
  out.pose = tracker_.update(input);
  out.hull_voxels = static_cast<int>(in.sets.hull.count());
  out.skin_voxels = static_cast<int>(in.sets.skin.size());
  return out;
}

void CaptureChain::restart_tracking(const Anthropometry* known) {
  tracker_.reset();
  if (known != nullptr) tracker_.set_known_body(*known);
}

flow::Stage<PoseFrame> CaptureChain::wire(flow::Stage<CameraFrames>& frames) {
  const int n = options_.parallel_frames;
  auto masks = frames.parallel("segment", n, [this](const CameraFrames& f) { return segment(f); });
  auto hulls = masks.parallel("carve", carve_on_gl_ ? 1 : n,
                              [this](const MaskFrame& m) { return carve(m); });
  auto sets = hulls.parallel("visibility", visibility_on_gl_ ? 1 : n,
                             [this](const HullFrame& h) { return visibility(h); });
  return sets.serial("track", [this](const SetsFrame& s) { return track(s); });
}

nlohmann::ordered_json cpu_json(const TraceSummary& summary, double cpu_s, int frames) {
  nlohmann::ordered_json j;
  j["process_s"] = cpu_s;
  j["ms_per_frame"] = frames > 0 ? cpu_s * 1e3 / frames : 0.0;
  j["cores_busy"] = summary.seconds > 0 ? cpu_s / summary.seconds : 0.0;
  nlohmann::ordered_json stages = nlohmann::ordered_json::object();
  for (std::size_t i = 1; i < summary.stage_cpu.size(); ++i) {
    stages[summary.stage_cpu[i].name] = summary.stage_cpu[i].mean_ms;
  }
  j["stage_ms_per_frame"] = stages;
  return j;
}

}  // namespace hullcap
