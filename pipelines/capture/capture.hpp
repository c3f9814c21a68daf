// The capture chain, shared by the offline and live pipelines: per frame set,
// segmentation (parallel over frames, and over cameras inside) -> carving
// (parallel over frames) -> visibility + skin voxels -> tracking (serial, in
// frame order). Wiring only: every stage is an actor's pure algorithm.
#pragma once

#include "actors/carving/carver.hpp"
#include "actors/segmentation/segmenter.hpp"
#include "actors/tracking/tracker.hpp"
#include "actors/visibility/visibility.hpp"
#include "runtime/flow/frame_set.hpp"
#include "runtime/flow/pipeline.hpp"
#include "runtime/geometry/camera.hpp"
#include "runtime/pool/buffer_pool.hpp"

#include <tbb/concurrent_queue.h>
#include <nlohmann/json_fwd.hpp>

#include <array>
#include <condition_variable>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

namespace hullcap {

struct CaptureOptions {
  SegmentationOptions segmentation;
  CarveOptions carving;          // grid (metres, cells) and backend
  VisibilityOptions visibility;  // item-buffer resolution
  TrackerOptions tracking;       // tracker thresholds
  int parallel_frames = 2;       // frames in a parallel stage at once [count]
  // Throws hullcap::Error naming the bad field.
  void check() const;
};

// Message: the N camera images of one instant as cv::Mat views. `owner`
// keeps pooled buffers alive when the images live in a pool (live sources);
// for a take decoded into memory the views share the decoded images.
struct CameraFrames {
  int frame = 0;
  double t = 0;  // seconds since the start of the take
  int count = 0;
  std::array<cv::Mat, FrameSet::kMaxCameras> images{};
  FrameSet owner;
};

// Message: silhouettes and skin masks of one frame set.
struct MaskFrame {
  int frame = 0;
  double t = 0;
  std::vector<cv::Mat> silhouettes;
  std::vector<cv::Mat> skins;
  int empty_cameras = 0;    // cameras whose silhouette is empty
  int covered_cameras = 0;  // cameras (nearly) all foreground
  // The pooled blocks the masks live in (the cv::Mat headers do not own
  // them); empty for masks allocated because the pool ran dry.
  std::vector<PooledBuffer> mask_blocks;
};

// Message: the carved hull, with the skin masks visibility needs.
struct HullFrame {
  int frame = 0;
  double t = 0;
  Occupancy hull;
  std::vector<cv::Mat> skins;
  std::vector<PooledBuffer> mask_blocks;  // keep the pooled skin masks alive
  int empty_cameras = 0;
};

// Message: the tracker's input sets.
struct SetsFrame {
  int frame = 0;
  double t = 0;
  ReconstructionSets sets;
};

// Message: one estimated pose, what the sinks write.
struct PoseFrame {
  double t = 0;
  PoseResult pose;
  int hull_voxels = 0;
  int skin_voxels = 0;
};

// Fixed set of instances, one per concurrent call of a parallel stage (an
// algorithm object owns scratch buffers and serves one call at a time).
template <typename T>
class InstancePool {
 public:
  void add(std::unique_ptr<T> instance) {
    free_.push(instance.get());
    all_.push_back(std::move(instance));
  }
  template <typename Fn>
  auto with(Fn&& fn) {
    T* t = nullptr;
    HULLCAP_CHECK(free_.try_pop(t), "instance pool exhausted: stage concurrency above pool size");
    struct Return {
      tbb::concurrent_queue<T*>* q;
      T* t;
      ~Return() { q->push(t); }
    } back{&free_, t};
    return fn(*t);
  }

 private:
  std::vector<std::unique_ptr<T>> all_;
  tbb::concurrent_queue<T*> free_;
};

// Runs jobs on one dedicated thread: for backends whose context belongs to
// one thread (the EGL carver and visibility).
class DedicatedThread {
 public:
  DedicatedThread();
  DedicatedThread(const DedicatedThread&) = delete;
  DedicatedThread& operator=(const DedicatedThread&) = delete;
  ~DedicatedThread();
  // Runs fn on the thread and waits for it; rethrows its exception.
  void run(const std::function<void()>& fn);

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<std::function<void()>> jobs_;
  bool quit_ = false;
  std::thread thread_;
};

// The algorithm instances of the chain and the wiring onto a pipeline.
class CaptureChain {
 public:
  // backgrounds[i]: camera i's empty-scene image(s). Throws hullcap::Error on
  // bad options or backgrounds (naming the camera). An EGL backend that is
  // unavailable falls back to the CPU with a logged warning.
  CaptureChain(const CaptureOptions& options, const Rig& rig,
               const std::vector<std::vector<cv::Mat>>& backgrounds);
  ~CaptureChain();

  // Appends segment -> carve -> visibility -> track to `frames`.
  flow::Stage<PoseFrame> wire(flow::Stage<CameraFrames>& frames);

  // The algorithm steps one by one (for tests and benchmarks).
  MaskFrame segment(const CameraFrames& in);
  HullFrame carve(const MaskFrame& in);
  SetsFrame visibility(const HullFrame& in);
  PoseFrame track(const SetsFrame& in);
  // Forgets the track (the next frame initialises again), and starts the
  // tracks with `known` when given (Tracker::set_known_body). Only between
  // runs of a pipeline wired from this chain.
  void restart_tracking(const Anthropometry* known = nullptr);

  [[nodiscard]] const std::string& carver_name() const { return carver_name_; }
  [[nodiscard]] const std::string& visibility_name() const { return visibility_name_; }
  [[nodiscard]] const CaptureOptions& options() const { return options_; }
  // The mask pool's counters (exhausted = frames whose masks were allocated).
  [[nodiscard]] PoolStats mask_pool_stats() const { return mask_pool_->stats(); }

 private:
  void warm_up(const std::vector<std::vector<cv::Mat>>& backgrounds);
  void acquire_masks(MaskSet& masks, std::vector<PooledBuffer>& blocks);

  CaptureOptions options_;
  Rig rig_;
  std::vector<Eigen::Vector3d> camera_centres_;  // for the tracker (torso_width_heading)
  InstancePool<MaskSetSegmenter> segmenters_;
  InstancePool<Carver> carvers_;
  InstancePool<Visibility> visibilities_;
  std::unique_ptr<DedicatedThread> gl_thread_;  // set when a backend is EGL
  bool carve_on_gl_ = false;
  bool visibility_on_gl_ = false;
  Tracker tracker_;
  std::unique_ptr<BufferPool> mask_pool_;  // silhouette and skin masks, one block each
  std::string carver_name_;
  std::string visibility_name_;
};

// The CPU figures of a run for summary.json: the process's CPU time over the
// pipeline (cpu_s, all threads) per frame, and each stage's CPU per frame
// (mean of its thread's CPU time; work it hands to other threads, such as a
// nested parallel_for, is in the process figure only).
nlohmann::ordered_json cpu_json(const TraceSummary& summary, double cpu_s, int frames);

}  // namespace hullcap
