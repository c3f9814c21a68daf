// The take folder (DESIGN.md): take.json, rig.yaml, background/cam<i>.png,
// cam<i>/<frame>.jpg|png, optional masks/ and truth.jsonl; writer and reader.
//
// Layout, with <i> the camera index in rig.yaml (0-based) and <frame> the frame
// index zero-padded to 6 digits (000123):
//   take.json                    TakeInfo (fps, frames, cameras, size, source, ...)
//   rig.yaml                     runtime/geometry read_rig / write_rig
//   background/cam<i>.png        empty-scene image per camera (lossless)
//   cam<i>/<frame>.jpg|png       BGR frames as a webcam delivers them
//   masks/cam<i>/<frame>_sil.png true silhouette (0 / 255), lossless, when written
//   masks/cam<i>/<frame>_skin.png true skin mask (0 / 255), lossless, when written
//   truth.jsonl                  one TruthRecord per frame (runtime/poses/poses_io.hpp)
#pragma once

#include "runtime/geometry/camera.hpp"
#include "runtime/poses/poses_io.hpp"

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

namespace hullcap {

enum class FrameFormat { kJpeg, kPng };
std::string_view to_string(FrameFormat f);           // "jpg" | "png"
FrameFormat parse_frame_format(std::string_view s);  // throws Error

// What take.json holds. Unknown keys of a read take.json are kept in `extra`.
struct TakeInfo {
  double fps = 30;  // frames per second
  int frames = 0;   // number of frames
  int cameras = 0;  // number of cameras (= rig size)
  int width = 0;    // pixels
  int height = 0;   // pixels
  FrameFormat format = FrameFormat::kJpeg;
  int jpeg_quality = 95;     // 0..100, used when format is jpg
  bool masks = false;        // masks/ folder present
  bool truth = false;        // truth.jsonl present
  std::string source;        // where the frames came from (e.g. the BVH file)
  nlohmann::json transform;  // BVH -> world transform (studio takes), or null
  std::uint64_t seed = 0;    // renderer seed (studio takes)
  double noise = 0;          // sensor noise sigma, 8-bit levels (studio takes)
  nlohmann::json extra = nlohmann::json::object();  // anything else worth recording

  // Throws hullcap::Error naming the bad field.
  void check() const;
  [[nodiscard]] nlohmann::json to_json() const;
  static TakeInfo from_json(const nlohmann::json& j, const std::string& where);
};

std::string frame_file_name(int frame, FrameFormat format);  // "000123.jpg"
std::string camera_folder(int camera);                       // "cam3"

// Writes a take folder. Frames may be written from several threads at once as
// long as each (frame, camera) pair is written by one thread; truth records and
// finish() must be called from one thread.
class TakeWriter {
 public:
  // Creates `dir` (and its sub-folders); throws Error if it cannot. An
  // existing take in `dir` is overwritten file by file.
  TakeWriter(std::filesystem::path dir, TakeInfo info, const Rig& rig);
  TakeWriter(const TakeWriter&) = delete;
  TakeWriter& operator=(const TakeWriter&) = delete;
  ~TakeWriter();

  void write_background(int camera, const cv::Mat& bgr);
  void write_frame(int frame, int camera, const cv::Mat& bgr);
  // Encodes a frame into `bytes` in the take's format (thread-safe), so the
  // caller can encode in parallel and write the file later.
  void encode_frame(const cv::Mat& bgr, std::vector<unsigned char>& bytes) const;
  void write_encoded_frame(int frame, int camera, const std::vector<unsigned char>& bytes);
  void write_masks(int frame, int camera, const cv::Mat& silhouette, const cv::Mat& skin);
  void write_truth(const TruthRecord& r);
  // Writes take.json with the final frame count. If it was not called (an
  // error ended the recording), the destructor writes it with the frames
  // whose truth line was written (or the planned count for a take without
  // truth), so what was recorded stays readable; errors are then logged.
  void finish(int frames);

  [[nodiscard]] const std::filesystem::path& dir() const { return dir_; }
  [[nodiscard]] const TakeInfo& info() const { return info_; }

 private:
  std::filesystem::path dir_;
  TakeInfo info_;
  std::ofstream truth_;
  bool finished_ = false;
  int truth_lines_ = 0;
};

// Reads and validates a take folder. Construction checks take.json, rig.yaml
// against the cameras and image sizes (first frame of each camera and each
// background), and that every camera folder holds every frame; problems throw
// hullcap::Error naming the file. Frame reads are thread-safe.
class TakeReader {
 public:
  explicit TakeReader(std::filesystem::path dir);

  [[nodiscard]] const TakeInfo& info() const { return info_; }
  [[nodiscard]] const Rig& rig() const { return rig_; }
  [[nodiscard]] int frames() const { return info_.frames; }
  [[nodiscard]] int cameras() const { return rig_.size(); }
  [[nodiscard]] const std::filesystem::path& dir() const { return dir_; }

  [[nodiscard]] std::filesystem::path frame_path(int frame, int camera) const;
  // Decodes one frame (BGR 8UC3); throws Error naming the file if it is missing,
  // unreadable or not the rig's size.
  [[nodiscard]] cv::Mat read_frame(int frame, int camera) const;
  // Decodes into `out`, reusing its buffer when the size matches.
  void read_frame_into(int frame, int camera, cv::Mat& out) const;
  [[nodiscard]] cv::Mat read_background(int camera) const;
  [[nodiscard]] bool has_masks() const { return info_.masks; }
  // Silhouette and skin mask (8UC1, 0 / 255) of a frame; throws if absent.
  void read_masks(int frame, int camera, cv::Mat& silhouette, cv::Mat& skin) const;
  [[nodiscard]] bool has_truth() const;
  [[nodiscard]] std::vector<TruthRecord> read_truth() const;
  // Every frame of every camera decoded into memory: [frame][camera].
  [[nodiscard]] std::vector<std::vector<cv::Mat>> read_all() const;

 private:
  [[nodiscard]] cv::Mat read_image(const std::filesystem::path& p, int flags, int camera) const;
  std::filesystem::path dir_;
  TakeInfo info_;
  Rig rig_;
};

}  // namespace hullcap
