#include "pipelines/stress/stress.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <sstream>

namespace hullcap::pipelines {
namespace {

StressOptions short_run(flow::SourcePolicy policy) {
  StressOptions o;
  o.cameras = 4;
  o.fps = 0;
  o.seconds = 0.2;
  o.width = 64;
  o.height = 48;
  o.policy = policy;
  return o;
}

TEST(Stress, ReplayProcessesEveryFrameInOrder) {
  const StressResult r = run_stress(short_run(flow::SourcePolicy::kReplay));
  EXPECT_GT(r.produced, 0u);
  EXPECT_EQ(r.summary.frames, r.produced);
  EXPECT_EQ(r.summary.drops, 0u);
  EXPECT_EQ(r.order_errors, 0u);
  EXPECT_EQ(r.pool.in_use, 0u);
  EXPECT_EQ(r.pool.exhausted, 0u);
  EXPECT_LE(r.counters.max_in_flight_seen, 4u);
}

TEST(Stress, EveryFrameGoesThroughTheGraphWithoutAnInlineBudget) {
  StressOptions o = short_run(flow::SourcePolicy::kReplay);
  o.inline_budget_us = 0;
  const StressResult r = run_stress(o);
  EXPECT_GT(r.produced, 0u);
  EXPECT_EQ(r.summary.frames, r.produced);
  EXPECT_EQ(r.counters.inlined, 0u);
  EXPECT_EQ(r.order_errors, 0u);
  EXPECT_EQ(r.pool.in_use, 0u);
}

TEST(Stress, LiveDropsWhenTheTrackerIsTooSlow) {
  StressOptions o = short_run(flow::SourcePolicy::kLive);
  o.track_cost_us = 2000;  // at most ~500 frame sets/s get through
  const StressResult r = run_stress(o);
  EXPECT_GT(r.summary.drops, 0u);
  EXPECT_EQ(r.summary.frames + r.summary.drops, r.produced);
  EXPECT_EQ(r.order_errors, 0u);
}

TEST(Stress, WritesAChromeTrace) {
  StressOptions o = short_run(flow::SourcePolicy::kReplay);
  o.seconds = 0.05;
  o.trace_records = 1000;
  std::ostringstream out;
  const StressResult r = run_stress(o, &out);
  const nlohmann::json j = nlohmann::json::parse(out.str());
  std::size_t frames = 0;
  for (const auto& e : j.at("traceEvents")) frames += e.value("cat", "") == "frame";
  EXPECT_EQ(frames, std::min<std::uint64_t>(r.summary.frames, 1000));
}

TEST(Stress, BadOptionsNameTheField) {
  StressOptions o;
  o.cameras = 0;
  try {
    o.check();
    FAIL() << "expected hullcap::Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cameras"), std::string::npos);
  }
  o = StressOptions{};
  o.in_flight = 0;
  EXPECT_THROW(o.check(), Error);
  o = StressOptions{};
  o.fps = -1;
  EXPECT_THROW(o.check(), Error);
}

}  // namespace
}  // namespace hullcap::pipelines
