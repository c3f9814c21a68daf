// Speed of the BVH reader on whole clips: parse, forward kinematics of every
// row, and the full load (parse + map + resample to 30 fps + warm-up). A
// "gold" iostream tokenizer of the same text is the yardstick beside the parser.
#include "runtime/motion/bvh.hpp"
#include "runtime/motion/motion.hpp"

#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {

std::string read_text(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void bm_parse(benchmark::State& state, const std::string& text) {
  for (auto _ : state) {
    hullcap::BvhClip clip = hullcap::parse_bvh_text(text, "bench.bvh");
    benchmark::DoNotOptimize(clip.motion.data());
    state.counters["frames"] = clip.frames;
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) *
                          static_cast<std::int64_t>(text.size()));
}

// Gold: whitespace tokens through std::istringstream and strtod.
void bm_gold_iostream(benchmark::State& state, const std::string& text) {
  for (auto _ : state) {
    std::istringstream in(text);
    std::string token;
    double sum = 0;
    while (in >> token) sum += std::strtod(token.c_str(), nullptr);
    benchmark::DoNotOptimize(sum);
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) *
                          static_cast<std::int64_t>(text.size()));
}

void bm_fk(benchmark::State& state, const std::string& text) {
  const hullcap::BvhClip clip = hullcap::parse_bvh_text(text, "bench.bvh");
  hullcap::BvhLocalPose local;
  hullcap::BvhGlobalPose global;
  for (auto _ : state) {
    for (int f = 0; f < clip.frames; ++f) {
      hullcap::bvh_local_pose(clip, f, local);
      hullcap::bvh_forward_kinematics(clip, local, global);
      benchmark::DoNotOptimize(global.position.data());
    }
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * clip.frames);
}

void bm_parse_fk(benchmark::State& state, const std::string& text) {
  hullcap::BvhLocalPose local;
  hullcap::BvhGlobalPose global;
  int frames = 0;
  for (auto _ : state) {
    const hullcap::BvhClip clip = hullcap::parse_bvh_text(text, "bench.bvh");
    for (int f = 0; f < clip.frames; ++f) {
      hullcap::bvh_local_pose(clip, f, local);
      hullcap::bvh_forward_kinematics(clip, local, global);
      benchmark::DoNotOptimize(global.position.data());
    }
    frames = clip.frames;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * frames);
}

void bm_load_motion(benchmark::State& state, const std::string& text) {
  hullcap::MotionOptions opts;
  opts.fps = 30;
  std::size_t frames = 0;
  for (auto _ : state) {
    const hullcap::BvhClip clip = hullcap::parse_bvh_text(text, "bench.bvh");
    const hullcap::MotionClip m = hullcap::motion_from_bvh(clip, opts);
    benchmark::DoNotOptimize(m.frames.data());
    frames = m.frames.size();
  }
  state.counters["out_frames"] = static_cast<double>(frames);
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::filesystem::path> files = {
      hullcap::default_motion_path(), hullcap::default_motion_path().parent_path() / "03_03.bvh"};
  const std::filesystem::path big =
      std::filesystem::path(HULLCAP_SHARED_DATA_DIR) / "cmu_mocap_bvh" / "mb" / "01_01.bvh";
  if (std::filesystem::exists(big)) files.push_back(big);
  static std::vector<std::string> texts;  // outlive the registered benchmarks
  texts.reserve(files.size());
  for (const auto& f : files) texts.push_back(read_text(f));
  for (std::size_t i = 0; i < files.size(); ++i) {
    const std::string name = files[i].filename().string();
    const std::string& text = texts[i];
    benchmark::RegisterBenchmark(("parse/" + name).c_str(), bm_parse, text)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("gold_iostream_tokens/" + name).c_str(), bm_gold_iostream, text)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("fk_all_rows/" + name).c_str(), bm_fk, text)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("parse_and_fk/" + name).c_str(), bm_parse_fk, text)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("load_motion_30fps/" + name).c_str(), bm_load_motion, text)
        ->Unit(benchmark::kMillisecond);
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
