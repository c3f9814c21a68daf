#include "runtime/take/take.hpp"

#include "runtime/core/error.hpp"

#include <spdlog/spdlog.h>
#include <opencv2/imgcodecs.hpp>

#include <system_error>

namespace hullcap {

namespace fs = std::filesystem;

std::string_view to_string(FrameFormat f) { return f == FrameFormat::kPng ? "png" : "jpg"; }

FrameFormat parse_frame_format(std::string_view s) {
  if (s == "jpg" || s == "jpeg") return FrameFormat::kJpeg;
  if (s == "png") return FrameFormat::kPng;
  throw Error(fmt::format("format '{}' is not one of jpg, png", s));
}

std::string frame_file_name(int frame, FrameFormat format) {
  return fmt::format("{:06d}.{}", frame, to_string(format));
}

std::string camera_folder(int camera) { return fmt::format("cam{}", camera); }

void TakeInfo::check() const {
  if (!(fps > 0 && fps <= 1000))
    throw Error(fmt::format("take: fps must be in (0, 1000], got {}", fps));
  if (frames < 0) throw Error(fmt::format("take: frames must be >= 0, got {}", frames));
  if (cameras < 1) throw Error(fmt::format("take: cameras must be >= 1, got {}", cameras));
  if (width < 1 || height < 1 || width > 16384 || height > 16384) {
    throw Error(fmt::format("take: size must be within 1..16384 pixels, got {}x{}", width, height));
  }
  if (jpeg_quality < 0 || jpeg_quality > 100) {
    throw Error(fmt::format("take: jpeg_quality must be in 0..100, got {}", jpeg_quality));
  }
  if (noise < 0) throw Error(fmt::format("take: noise must be >= 0, got {}", noise));
}

nlohmann::json TakeInfo::to_json() const {
  nlohmann::ordered_json j;
  j["fps"] = fps;
  j["frames"] = frames;
  j["cameras"] = cameras;
  j["size"] = {width, height};
  j["format"] = std::string(to_string(format));
  j["jpeg_quality"] = jpeg_quality;
  j["frame_files"] = fmt::format("cam<i>/<frame:06d>.{}", to_string(format));
  j["masks"] = masks;
  j["truth"] = truth;
  j["source"] = source;
  j["transform"] = transform;
  j["seed"] = seed;
  j["noise"] = noise;
  for (const auto& [k, v] : extra.items()) {
    if (!j.contains(k)) j[k] = v;
  }
  return nlohmann::json(j);
}

TakeInfo TakeInfo::from_json(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object()) throw Error(fmt::format("{}: expected a JSON object", where));
  TakeInfo info;
  auto need = [&](const char* key) -> const nlohmann::json& {
    const auto it = j.find(key);
    if (it == j.end()) throw Error(fmt::format("{}: missing field '{}'", where, key));
    return *it;
  };
  const char* current = "";
  try {
    current = "fps";
    info.fps = need("fps").get<double>();
    current = "frames";
    info.frames = need("frames").get<int>();
    current = "cameras";
    info.cameras = need("cameras").get<int>();
    current = "size";
    const auto& size = need("size");
    if (!size.is_array() || size.size() != 2) {
      throw Error(fmt::format("{}: field 'size' must be [width, height]", where));
    }
    info.width = size[0].get<int>();
    info.height = size[1].get<int>();
    current = "format";
    if (j.contains("format")) info.format = parse_frame_format(j["format"].get<std::string>());
    current = "jpeg_quality";
    if (j.contains("jpeg_quality")) info.jpeg_quality = j["jpeg_quality"].get<int>();
    current = "masks";
    if (j.contains("masks")) info.masks = j["masks"].get<bool>();
    current = "truth";
    if (j.contains("truth")) info.truth = j["truth"].get<bool>();
    current = "source";
    if (j.contains("source") && j["source"].is_string())
      info.source = j["source"].get<std::string>();
    current = "transform";
    if (j.contains("transform")) info.transform = j["transform"];
    current = "seed";
    if (j.contains("seed")) info.seed = j["seed"].get<std::uint64_t>();
    current = "noise";
    if (j.contains("noise")) info.noise = j["noise"].get<double>();
  } catch (const nlohmann::json::exception& e) {
    throw Error(fmt::format("{}: field '{}' has the wrong type: {}", where, current, e.what()));
  } catch (const Error& e) {
    const std::string what = e.what();
    if (what.rfind(where, 0) == 0) throw;
    throw Error(fmt::format("{}: field '{}': {}", where, current, what));
  }
  for (const auto& [k, v] : j.items()) {
    static const char* const kKnown[] = {
        "fps",   "frames", "cameras", "size",      "format", "jpeg_quality", "frame_files",
        "masks", "truth",  "source",  "transform", "seed",   "noise"};
    bool known = false;
    for (const char* name : kKnown) known = known || k == name;
    if (!known) info.extra[k] = v;
  }
  try {
    info.check();
  } catch (const Error& e) {
    throw Error(fmt::format("{}: {}", where, e.what()));
  }
  return info;
}

namespace {

void make_dirs(const fs::path& p) {
  std::error_code ec;
  fs::create_directories(p, ec);
  if (ec) throw Error(fmt::format("{}: cannot create folder: {}", p.string(), ec.message()));
}

void write_bytes(const fs::path& p, const std::vector<unsigned char>& bytes) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
  if (!out) throw Error(fmt::format("{}: cannot write file", p.string()));
}

void write_png(const fs::path& p, const cv::Mat& img) {
  std::vector<unsigned char> bytes;
  // Fast PNG compression: masks and backgrounds are written often, read rarely.
  if (!cv::imencode(".png", img, bytes, {cv::IMWRITE_PNG_COMPRESSION, 1})) {
    throw Error(fmt::format("{}: cannot encode PNG", p.string()));
  }
  write_bytes(p, bytes);
}

}  // namespace

TakeWriter::TakeWriter(fs::path dir, TakeInfo info, const Rig& rig)
    : dir_(std::move(dir)), info_(std::move(info)) {
  info_.cameras = rig.size();
  info_.check();
  for (const Camera& c : rig.cameras) {
    if (c.width != info_.width || c.height != info_.height) {
      throw Error(fmt::format("{}: camera '{}' is {}x{} but the take is {}x{}",
                              (dir_ / "rig.yaml").string(), c.name, c.width, c.height, info_.width,
                              info_.height));
    }
  }
  make_dirs(dir_ / "background");
  for (int i = 0; i < rig.size(); ++i) {
    make_dirs(dir_ / camera_folder(i));
    if (info_.masks) make_dirs(dir_ / "masks" / camera_folder(i));
  }
  write_rig(rig, dir_ / "rig.yaml");
  if (info_.truth) {
    truth_.open(dir_ / "truth.jsonl", std::ios::trunc);
    if (!truth_) throw Error(fmt::format("{}: cannot write file", (dir_ / "truth.jsonl").string()));
  }
}

TakeWriter::~TakeWriter() {
  if (finished_) return;
  try {
    const int frames = truth_.is_open() ? truth_lines_ : info_.frames;
    if (frames != info_.frames) {
      spdlog::warn("{}: take ended early: {} of {} frames", dir_.string(), frames, info_.frames);
    }
    finish(frames);
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
  }
}

void TakeWriter::write_background(int camera, const cv::Mat& bgr) {
  write_png(dir_ / "background" / fmt::format("{}.png", camera_folder(camera)), bgr);
}

void TakeWriter::encode_frame(const cv::Mat& bgr, std::vector<unsigned char>& bytes) const {
  bool ok = false;
  if (info_.format == FrameFormat::kJpeg) {
    ok = cv::imencode(".jpg", bgr, bytes, {cv::IMWRITE_JPEG_QUALITY, info_.jpeg_quality});
  } else {
    ok = cv::imencode(".png", bgr, bytes, {cv::IMWRITE_PNG_COMPRESSION, 1});
  }
  if (!ok) throw Error(fmt::format("{}: cannot encode frame", dir_.string()));
}

void TakeWriter::write_encoded_frame(int frame, int camera,
                                     const std::vector<unsigned char>& bytes) {
  write_bytes(dir_ / camera_folder(camera) / frame_file_name(frame, info_.format), bytes);
}

void TakeWriter::write_frame(int frame, int camera, const cv::Mat& bgr) {
  std::vector<unsigned char> bytes;
  encode_frame(bgr, bytes);
  write_encoded_frame(frame, camera, bytes);
}

void TakeWriter::write_masks(int frame, int camera, const cv::Mat& silhouette,
                             const cv::Mat& skin) {
  const fs::path d = dir_ / "masks" / camera_folder(camera);
  write_png(d / fmt::format("{:06d}_sil.png", frame), silhouette);
  write_png(d / fmt::format("{:06d}_skin.png", frame), skin);
}

void TakeWriter::write_truth(const TruthRecord& r) {
  HULLCAP_CHECK(truth_.is_open(), "take writer was created without truth");
  truth_ << to_json_line(r) << '\n';
  ++truth_lines_;
}

void TakeWriter::finish(int frames) {
  finished_ = true;
  info_.frames = frames;
  if (truth_.is_open()) {
    truth_.flush();
    if (!truth_) throw Error(fmt::format("{}: write failed", (dir_ / "truth.jsonl").string()));
    truth_.close();
  }
  std::ofstream out(dir_ / "take.json", std::ios::trunc);
  out << info_.to_json().dump(2) << '\n';
  if (!out) throw Error(fmt::format("{}: cannot write file", (dir_ / "take.json").string()));
}

TakeReader::TakeReader(fs::path dir) : dir_(std::move(dir)) {
  if (!fs::is_directory(dir_)) throw Error(fmt::format("{}: take folder not found", dir_.string()));
  const fs::path json_path = dir_ / "take.json";
  std::ifstream in(json_path);
  if (!in) throw Error(fmt::format("{}: cannot open (not a take folder?)", json_path.string()));
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw Error(fmt::format("{}: not valid JSON: {}", json_path.string(), e.what()));
  }
  info_ = TakeInfo::from_json(j, json_path.string());
  const fs::path rig_path = dir_ / "rig.yaml";
  if (!fs::exists(rig_path)) throw Error(fmt::format("{}: missing rig file", rig_path.string()));
  rig_ = read_rig(rig_path);
  if (rig_.size() != info_.cameras) {
    throw Error(fmt::format("{}: has {} cameras but {} says \"cameras\": {}", rig_path.string(),
                            rig_.size(), json_path.string(), info_.cameras));
  }
  for (int c = 0; c < rig_.size(); ++c) {
    const Camera& cam = rig_.cameras[static_cast<std::size_t>(c)];
    if (cam.width != info_.width || cam.height != info_.height) {
      throw Error(fmt::format("{}: camera {} ('{}') is {}x{} but {} says size {}x{}",
                              rig_path.string(), c, cam.name, cam.width, cam.height,
                              json_path.string(), info_.width, info_.height));
    }
    const fs::path folder = dir_ / camera_folder(c);
    if (!fs::is_directory(folder)) {
      throw Error(fmt::format("{}: camera folder missing (rig.yaml has {} cameras)",
                              folder.string(), rig_.size()));
    }
    for (int f = 0; f < info_.frames; ++f) {
      const fs::path p = frame_path(f, c);
      if (!fs::exists(p)) {
        throw Error(fmt::format("{}: frame missing ({} says {} frames)", p.string(),
                                json_path.string(), info_.frames));
      }
    }
    // Decoding checks the size against the rig; one frame per camera and the
    // background here, every other frame when it is read.
    if (info_.frames > 0) (void)read_frame(0, c);
    const fs::path bg = dir_ / "background" / fmt::format("{}.png", camera_folder(c));
    if (fs::exists(bg)) (void)read_image(bg, cv::IMREAD_COLOR, c);
  }
  if (info_.masks && info_.frames > 0) {
    cv::Mat sil, skin;
    for (int c = 0; c < rig_.size(); ++c) read_masks(0, c, sil, skin);
  }
}

fs::path TakeReader::frame_path(int frame, int camera) const {
  return dir_ / camera_folder(camera) / frame_file_name(frame, info_.format);
}

cv::Mat TakeReader::read_image(const fs::path& p, int flags, int camera) const {
  HULLCAP_CHECK(camera >= 0 && camera < rig_.size(), "camera {} out of range", camera);
  cv::Mat img = cv::imread(p.string(), flags);
  if (img.empty()) throw Error(fmt::format("{}: missing or not a readable image", p.string()));
  const Camera& cam = rig_.cameras[static_cast<std::size_t>(camera)];
  if (img.cols != cam.width || img.rows != cam.height) {
    throw Error(fmt::format("{}: image is {}x{} but {} camera {} is {}x{}", p.string(), img.cols,
                            img.rows, (dir_ / "rig.yaml").string(), camera, cam.width, cam.height));
  }
  return img;
}

cv::Mat TakeReader::read_frame(int frame, int camera) const {
  HULLCAP_CHECK(frame >= 0 && frame < info_.frames, "frame {} out of range", frame);
  return read_image(frame_path(frame, camera), cv::IMREAD_COLOR, camera);
}

void TakeReader::read_frame_into(int frame, int camera, cv::Mat& out) const {
  HULLCAP_CHECK(frame >= 0 && frame < info_.frames, "frame {} out of range", frame);
  const fs::path p = frame_path(frame, camera);
  std::ifstream in(p, std::ios::binary | std::ios::ate);
  if (!in) throw Error(fmt::format("{}: missing frame", p.string()));
  std::vector<unsigned char> bytes(static_cast<std::size_t>(in.tellg()));
  in.seekg(0);
  in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  if (!in) throw Error(fmt::format("{}: cannot read frame", p.string()));
  const Camera& cam = rig_.cameras[static_cast<std::size_t>(camera)];
  out.create(cam.height, cam.width, CV_8UC3);
  cv::Mat decoded = cv::imdecode(bytes, cv::IMREAD_COLOR, &out);
  if (decoded.empty()) throw Error(fmt::format("{}: not a readable image", p.string()));
  if (decoded.cols != cam.width || decoded.rows != cam.height) {
    throw Error(fmt::format("{}: image is {}x{} but {} camera {} is {}x{}", p.string(),
                            decoded.cols, decoded.rows, (dir_ / "rig.yaml").string(), camera,
                            cam.width, cam.height));
  }
  if (decoded.data != out.data) decoded.copyTo(out);
}

cv::Mat TakeReader::read_background(int camera) const {
  return read_image(dir_ / "background" / fmt::format("{}.png", camera_folder(camera)),
                    cv::IMREAD_COLOR, camera);
}

void TakeReader::read_masks(int frame, int camera, cv::Mat& silhouette, cv::Mat& skin) const {
  if (!info_.masks) {
    throw Error(fmt::format("{}: take has no masks (record it with --masks)",
                            (dir_ / "take.json").string()));
  }
  const fs::path d = dir_ / "masks" / camera_folder(camera);
  silhouette = read_image(d / fmt::format("{:06d}_sil.png", frame), cv::IMREAD_GRAYSCALE, camera);
  skin = read_image(d / fmt::format("{:06d}_skin.png", frame), cv::IMREAD_GRAYSCALE, camera);
}

bool TakeReader::has_truth() const { return fs::exists(dir_ / "truth.jsonl"); }

std::vector<TruthRecord> TakeReader::read_truth() const {
  auto records = hullcap::read_truth(dir_ / "truth.jsonl");
  if (static_cast<int>(records.size()) != info_.frames) {
    throw Error(fmt::format("{}: has {} lines but take.json says {} frames",
                            (dir_ / "truth.jsonl").string(), records.size(), info_.frames));
  }
  return records;
}

std::vector<std::vector<cv::Mat>> TakeReader::read_all() const {
  std::vector<std::vector<cv::Mat>> out(static_cast<std::size_t>(info_.frames));
  for (int f = 0; f < info_.frames; ++f) {
    auto& row = out[static_cast<std::size_t>(f)];
    row.resize(static_cast<std::size_t>(rig_.size()));
    for (int c = 0; c < rig_.size(); ++c) row[static_cast<std::size_t>(c)] = read_frame(f, c);
  }
  return out;
}

}  // namespace hullcap
