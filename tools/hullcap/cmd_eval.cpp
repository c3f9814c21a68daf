// `hullcap eval`: scores poses.jsonl against a studio take's truth.jsonl.
#include "runtime/core/error.hpp"
#include "runtime/poses/evaluation.hpp"
#include "tools/hullcap/command.hpp"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <fstream>
#include <memory>

namespace hullcap::cli {
namespace {

struct EvalArgs {
  std::string truth;
  std::string poses;
  std::string json;
  int skip = 0;
};

nlohmann::json to_json(const EvalReport& r) {
  nlohmann::ordered_json j;
  j["frames"] = r.frames;
  j["lost_frames"] = r.lost_frames;
  j["mpjpe_mm"] = r.mpjpe_mm;
  j["pck50"] = r.pck50;
  j["pck100"] = r.pck100;
  j["longest_lost_s"] = r.longest_lost_s;
  j["first_tracking_s"] = r.first_tracking_s;
  j["heading_deg"] = {
      {"median", r.heading_median_deg}, {"p90", r.heading_p90_deg}, {"frames", r.heading_frames}};
  nlohmann::ordered_json per = nlohmann::ordered_json::object();
  for (int i = 0; i < kNumJoints; ++i) {
    const JointScore& s = r.joints[static_cast<std::size_t>(i)];
    per[std::string(kJointNames[static_cast<std::size_t>(i)])] = {
        {"mpjpe_mm", s.mpjpe_mm},
        {"pck50", s.pck50},
        {"pck100", s.pck100},
        {"lost_frames", s.lost_frames},
        {"longest_lost_s", s.longest_lost_s}};
  }
  j["joints"] = per;
  return j;
}

HULLCAP_COMMAND("eval", "score poses.jsonl against a take's truth.jsonl (MPJPE, PCK, losses)",
                [](CLI::App& app) -> Runner {
                  auto a = std::make_shared<EvalArgs>();
                  app.add_option("--truth", a->truth, "TAKE/truth.jsonl")->required();
                  app.add_option("--poses", a->poses, "OUT/poses.jsonl")->required();
                  app.add_option("--json", a->json, "also write the report as JSON to this file");
                  app.add_option("--skip", a->skip, "frames excluded at the start (count)")
                      ->check(CLI::NonNegativeNumber);
                  return [a] {
                    const auto truth = read_truth(a->truth);
                    const auto poses = read_poses(a->poses);
                    EvalOptions opt;
                    opt.skip_frames = a->skip;
                    const EvalReport r = evaluate(truth, poses, opt, a->truth, a->poses);
                    std::fputs(format_table(r).c_str(), stdout);
                    if (!a->json.empty()) {
                      std::ofstream out(a->json);
                      if (!out) throw Error(fmt::format("{}: cannot write", a->json));
                      out << to_json(r).dump(2) << "\n";
                    }
                    std::printf("mpjpe_mm=%.2f pck100=%.4f lost_frames=%d\n", r.mpjpe_mm, r.pck100,
                                r.lost_frames);
                    return 0;
                  };
                });

}  // namespace
}  // namespace hullcap::cli
