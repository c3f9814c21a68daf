// Take folder: writer / reader round trip and the reader's validation errors.
#include "runtime/take/take.hpp"

#include "runtime/core/error.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <filesystem>
#include <fstream>
#include <random>

namespace hullcap {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("hullcap_take_test_" + name);
  fs::remove_all(d);
  return d;
}

Rig small_rig(int n, int w, int h) {
  Rig rig;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * M_PI * i / n;
    Camera c = look_at_camera({3 * std::cos(a), 3 * std::sin(a), 2}, {0, 0, 1}, w, h, 300);
    c.name = fmt::format("cam{}", i);
    c.dist = {-0.05, 0.01, 0, 0, 0};
    rig.cameras.push_back(c);
  }
  return rig;
}

cv::Mat random_image(int w, int h, int type, unsigned seed) {
  cv::Mat m(h, w, type);
  cv::RNG rng(seed);
  rng.fill(m, cv::RNG::UNIFORM, 0, 256);
  return m;
}

TakeInfo info_for(const Rig& rig, int frames, FrameFormat format) {
  TakeInfo info;
  info.fps = 30;
  info.frames = frames;
  info.cameras = rig.size();
  info.width = rig.cameras[0].width;
  info.height = rig.cameras[0].height;
  info.format = format;
  info.masks = true;
  info.truth = true;
  info.source = "unit test";
  info.transform = {{"scale", 0.056444}};
  info.seed = 7;
  info.noise = 2.5;
  info.extra["generator"] = "take_test";
  return info;
}

// Writes a complete little take and returns what was written.
struct Written {
  std::vector<std::vector<cv::Mat>> frames, sils, skins;
  std::vector<TruthRecord> truth;
};

Written write_take(const fs::path& dir, const Rig& rig, int frames, FrameFormat format) {
  Written w;
  TakeWriter writer(dir, info_for(rig, frames, format), rig);
  const int width = rig.cameras[0].width, height = rig.cameras[0].height;
  for (int c = 0; c < rig.size(); ++c)
    writer.write_background(c, random_image(width, height, CV_8UC3, 100 + c));
  for (int f = 0; f < frames; ++f) {
    w.frames.emplace_back();
    w.sils.emplace_back();
    w.skins.emplace_back();
    for (int c = 0; c < rig.size(); ++c) {
      cv::Mat img = random_image(width, height, CV_8UC3, static_cast<unsigned>(f * 10 + c));
      cv::Mat sil =
          random_image(width, height, CV_8UC1, static_cast<unsigned>(f * 10 + c + 500)) > 128;
      cv::Mat skin =
          random_image(width, height, CV_8UC1, static_cast<unsigned>(f * 10 + c + 900)) > 200;
      writer.write_frame(f, c, img);
      writer.write_masks(f, c, sil, skin);
      w.frames.back().push_back(img);
      w.sils.back().push_back(sil);
      w.skins.back().push_back(skin);
    }
    TruthRecord r;
    r.frame = f;
    r.t = f / 30.0;
    for (int j = 0; j < kNumJoints; ++j)
      r.joints[static_cast<std::size_t>(j)] = {0.1 * j, -0.2 * f, 1.0 + 0.01 * j};
    r.in_volume = f != 1;
    writer.write_truth(r);
    w.truth.push_back(r);
  }
  writer.finish(frames);
  return w;
}

TEST(TakeFormat, FrameFileNamesAreZeroPadded) {
  EXPECT_EQ(frame_file_name(123, FrameFormat::kJpeg), "000123.jpg");
  EXPECT_EQ(frame_file_name(0, FrameFormat::kPng), "000000.png");
  EXPECT_EQ(camera_folder(3), "cam3");
  EXPECT_EQ(parse_frame_format("png"), FrameFormat::kPng);
  EXPECT_THROW(parse_frame_format("bmp"), Error);
}

TEST(TakeWriter, RoundTripsLosslessTake) {
  const fs::path dir = fresh_dir("roundtrip");
  const Rig rig = small_rig(3, 64, 48);
  const Written w = write_take(dir, rig, 3, FrameFormat::kPng);

  const TakeReader reader(dir);
  EXPECT_EQ(reader.frames(), 3);
  EXPECT_EQ(reader.cameras(), 3);
  EXPECT_DOUBLE_EQ(reader.info().fps, 30);
  EXPECT_EQ(reader.info().width, 64);
  EXPECT_EQ(reader.info().height, 48);
  EXPECT_EQ(reader.info().source, "unit test");
  EXPECT_EQ(reader.info().seed, 7u);
  EXPECT_DOUBLE_EQ(reader.info().noise, 2.5);
  EXPECT_DOUBLE_EQ(reader.info().transform["scale"].get<double>(), 0.056444);
  EXPECT_EQ(reader.info().extra["generator"], "take_test");
  EXPECT_TRUE(reader.has_masks());
  for (int c = 0; c < 3; ++c) {
    EXPECT_TRUE(reader.rig().cameras[static_cast<std::size_t>(c)].K.isApprox(
        rig.cameras[static_cast<std::size_t>(c)].K));
    EXPECT_TRUE(reader.rig().cameras[static_cast<std::size_t>(c)].R.isApprox(
        rig.cameras[static_cast<std::size_t>(c)].R));
  }
  const auto all = reader.read_all();
  ASSERT_EQ(all.size(), 3u);
  cv::Mat reused;
  for (int f = 0; f < 3; ++f) {
    for (int c = 0; c < 3; ++c) {
      const auto fi = static_cast<std::size_t>(f), ci = static_cast<std::size_t>(c);
      EXPECT_EQ(cv::norm(all[fi][ci], w.frames[fi][ci], cv::NORM_INF), 0.0);
      reader.read_frame_into(f, c, reused);
      EXPECT_EQ(cv::norm(reused, w.frames[fi][ci], cv::NORM_INF), 0.0);
      cv::Mat sil, skin;
      reader.read_masks(f, c, sil, skin);
      EXPECT_EQ(cv::norm(sil, w.sils[fi][ci], cv::NORM_INF), 0.0);
      EXPECT_EQ(cv::norm(skin, w.skins[fi][ci], cv::NORM_INF), 0.0);
    }
  }
  const auto truth = reader.read_truth();
  ASSERT_EQ(truth.size(), 3u);
  for (std::size_t f = 0; f < 3; ++f) {
    EXPECT_EQ(truth[f].frame, w.truth[f].frame);
    EXPECT_NEAR(truth[f].t, w.truth[f].t, 1e-6);
    EXPECT_EQ(truth[f].in_volume, w.truth[f].in_volume);
    for (int j = 0; j < kNumJoints; ++j) {
      EXPECT_LT((truth[f].joints[static_cast<std::size_t>(j)] -
                 w.truth[f].joints[static_cast<std::size_t>(j)])
                    .norm(),
                1e-6);
    }
  }
  EXPECT_EQ(reader.read_background(1).size(), cv::Size(64, 48));
}

TEST(TakeWriter, JpegFramesAreCloseToTheOriginal) {
  const fs::path dir = fresh_dir("jpeg");
  const Rig rig = small_rig(3, 64, 48);
  TakeInfo info = info_for(rig, 1, FrameFormat::kJpeg);
  info.masks = false;
  info.truth = false;
  cv::Mat smooth(48, 64, CV_8UC3);
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 64; ++x)
      smooth.at<cv::Vec3b>(y, x) =
          cv::Vec3b(static_cast<unsigned char>(x * 3), static_cast<unsigned char>(y * 4), 128);
  {
    TakeWriter writer(dir, info, rig);
    for (int c = 0; c < 3; ++c) writer.write_frame(0, c, smooth);
  }  // the destructor writes take.json
  const TakeReader reader(dir);
  EXPECT_EQ(reader.info().format, FrameFormat::kJpeg);
  EXPECT_TRUE(fs::exists(dir / "cam2" / "000000.jpg"));
  const cv::Mat back = reader.read_frame(0, 2);
  EXPECT_LT(cv::norm(back, smooth, cv::NORM_L1) / static_cast<double>(smooth.total() * 3), 2.0);
}

TEST(TakeWriter, TakeEndedEarlyKeepsTheFramesWritten) {
  const fs::path dir = fresh_dir("early");
  const Rig rig = small_rig(3, 32, 24);
  {
    TakeWriter writer(dir, info_for(rig, 5, FrameFormat::kPng), rig);
    for (int f = 0; f < 2; ++f) {
      for (int c = 0; c < 3; ++c) {
        writer.write_frame(f, c, random_image(32, 24, CV_8UC3, 3));
        writer.write_masks(f, c, cv::Mat::zeros(24, 32, CV_8UC1), cv::Mat::zeros(24, 32, CV_8UC1));
      }
      TruthRecord r;
      r.frame = f;
      writer.write_truth(r);
    }
  }  // no finish(): as when an error stops the recording
  const TakeReader reader(dir);
  EXPECT_EQ(reader.frames(), 2);
  EXPECT_EQ(reader.read_truth().size(), 2u);
}

std::string error_of(const fs::path& dir) {
  try {
    const TakeReader reader(dir);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(TakeReader, MissingCameraFolderNamesIt) {
  const fs::path dir = fresh_dir("missing_cam");
  write_take(dir, small_rig(3, 32, 24), 2, FrameFormat::kPng);
  fs::remove_all(dir / "cam1");
  EXPECT_THAT(error_of(dir), HasSubstr((dir / "cam1").string()));
}

TEST(TakeReader, MissingFrameNamesIt) {
  const fs::path dir = fresh_dir("missing_frame");
  write_take(dir, small_rig(3, 32, 24), 2, FrameFormat::kPng);
  fs::remove(dir / "cam2" / "000001.png");
  EXPECT_THAT(error_of(dir), HasSubstr("cam2/000001.png"));
}

TEST(TakeReader, FrameOfAnotherSizeNamesTheFile) {
  const fs::path dir = fresh_dir("wrong_size");
  write_take(dir, small_rig(3, 32, 24), 2, FrameFormat::kPng);
  cv::imwrite((dir / "cam0" / "000000.png").string(), random_image(40, 24, CV_8UC3, 1));
  const std::string e = error_of(dir);
  EXPECT_THAT(e, HasSubstr("cam0/000000.png"));
  EXPECT_THAT(e, HasSubstr("40x24"));
  // A later frame of a differing size is caught when it is read.
  const fs::path dir2 = fresh_dir("wrong_size_later");
  write_take(dir2, small_rig(3, 32, 24), 2, FrameFormat::kPng);
  cv::imwrite((dir2 / "cam1" / "000001.png").string(), random_image(32, 20, CV_8UC3, 1));
  const TakeReader reader(dir2);
  try {
    (void)reader.read_frame(1, 1);
    ADD_FAILURE() << "no error for a frame of another size";
  } catch (const Error& ex) {
    EXPECT_THAT(ex.what(), HasSubstr("cam1/000001.png"));
  }
}

TEST(TakeReader, RigThatDoesNotMatchTheTakeNamesRigYaml) {
  const fs::path dir = fresh_dir("rig_mismatch");
  write_take(dir, small_rig(3, 32, 24), 1, FrameFormat::kPng);
  write_rig(small_rig(4, 32, 24), dir / "rig.yaml");
  EXPECT_THAT(error_of(dir), HasSubstr("rig.yaml"));
  // Cameras of another image size than the frames.
  write_rig(small_rig(3, 64, 48), dir / "rig.yaml");
  EXPECT_THAT(error_of(dir), HasSubstr("rig.yaml"));
}

TEST(TakeReader, BadTakeJsonNamesIt) {
  const fs::path dir = fresh_dir("bad_json");
  write_take(dir, small_rig(3, 32, 24), 1, FrameFormat::kPng);
  { std::ofstream(dir / "take.json") << "{\"fps\": 30, \"frames\": 1,"; }
  EXPECT_THAT(error_of(dir), HasSubstr("take.json"));
  {
    std::ofstream(dir / "take.json")
        << R"({"fps": "fast", "frames": 1, "cameras": 3, "size": [32, 24]})";
  }
  const std::string e = error_of(dir);
  EXPECT_THAT(e, HasSubstr("take.json"));
  EXPECT_THAT(e, HasSubstr("fps"));
  fs::remove(dir / "take.json");
  EXPECT_THAT(error_of(dir), HasSubstr("take.json"));
  EXPECT_THAT(error_of(dir / "nowhere"), HasSubstr("nowhere"));
}

}  // namespace
}  // namespace hullcap
