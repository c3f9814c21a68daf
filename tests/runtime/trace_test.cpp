#include "runtime/trace/trace.hpp"
#include "runtime/flow/pipeline.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <map>
#include <sstream>
#include <stdexcept>

namespace hullcap {
namespace {

TEST(LatencyHistogram, QuantilesWithinTwoPercent) {
  LatencyHistogram h;
  for (std::int64_t v = 1; v <= 100000; ++v) h.add(v * 1000);  // 1 µs .. 100 ms
  EXPECT_EQ(h.count(), 100000u);
  EXPECT_NEAR(h.quantile_ns(0.50), 50e6, 50e6 * 0.02);
  EXPECT_NEAR(h.quantile_ns(0.99), 99e6, 99e6 * 0.02);
  EXPECT_NEAR(h.mean_ns(), 50.0005e6, 1.0);
  EXPECT_EQ(h.max_ns(), 100000 * 1000);
}

TEST(LatencyHistogram, SmallValuesAreExactAndEmptyIsZero) {
  LatencyHistogram h;
  EXPECT_EQ(h.quantile_ns(0.5), 0.0);
  for (int i = 0; i < 10; ++i) h.add(7);
  h.add(40);
  EXPECT_EQ(h.quantile_ns(0.5), 7.0);
  EXPECT_EQ(h.quantile_ns(1.0), 40.0);
}

TEST(TraceSummary, JsonHasTheFiguresOfTheRun) {
  TraceCollector c({"src", "work", "sink"}, TraceOptions{});
  for (int i = 0; i < 10; ++i) {
    TraceRecord r;
    r.frame_id = static_cast<std::uint64_t>(i);
    r.capture_ns = 1'000'000 + i * 1'000'000;
    r.enqueue_ns = r.capture_ns;
    r.admit_ns = r.capture_ns + 1000;
    r.spans[1] = Span{r.admit_ns, r.admit_ns + 500'000, 0};
    r.spans[2] = Span{r.admit_ns + 500'000, r.admit_ns + 600'000, 0};
    r.done_ns = r.admit_ns + 600'000;
    c.add_frame(r);
  }
  c.add_drop(99, 5'000'000, "test");
  const nlohmann::json j = to_json(c.summary());
  EXPECT_EQ(j.at("frames"), 10);
  EXPECT_EQ(j.at("drops"), 1);
  EXPECT_EQ(j.at("stages").size(), 3u);
  EXPECT_EQ(j.at("stages")[1].at("name"), "work");
  EXPECT_NEAR(j.at("stages")[1].at("p50_ms").get<double>(), 0.5, 0.01);
  EXPECT_NEAR(j.at("end_to_end").at("p99_ms").get<double>(), 0.601, 0.01);
  EXPECT_GT(j.at("fps").get<double>(), 0.0);
}

// Runs a real pipeline with failures and live drops, writes the Chrome
// trace, parses it back and checks that every stage span lies inside its
// frame's end-to-end span on the same track.
TEST(ChromeTrace, ParsesAndStageSpansNestInTheirFrame) {
  flow::PipelineOptions o;
  o.policy = flow::SourcePolicy::kLive;
  o.max_in_flight = 3;
  o.trace.max_records = 10000;
  flow::Pipeline pipe(o);
  auto [feed, frames] = pipe.source<int>("cameras");
  auto a = frames.parallel("segment \"quoted\"", 2, [](const int& v) {
    if (v % 13 == 0) throw std::runtime_error("no silhouette");
    return v;
  });
  auto b = a.serial("track", [](const int& v) { return v; });
  b.sink("sink", [](const flow::FrameStatus&, const int*) {});
  pipe.start();
  for (int i = 0; i < 300; ++i) feed.push(static_cast<std::uint64_t>(i), monotonic_ns(), i);
  pipe.stop();
  pipe.wait();

  std::ostringstream out;
  pipe.trace().write_chrome_trace(out);
  const nlohmann::json j = nlohmann::json::parse(out.str());
  ASSERT_TRUE(j.contains("traceEvents"));
  struct Box {
    double ts = 0, end = 0;
    int tid = -1;
  };
  std::map<std::uint64_t, Box> frame_box;
  int errors = 0, drops = 0, stage_spans = 0;
  for (const auto& e : j.at("traceEvents")) {
    const std::string ph = e.at("ph");
    if (ph == "X" && e.at("cat") == "frame") {
      const double ts = e.at("ts");
      frame_box[e.at("args").at("frame_id").get<std::uint64_t>()] =
          Box{ts, ts + e.at("dur").get<double>(), e.at("tid").get<int>()};
    }
    if (ph == "i") {
      errors += e.at("name") == "error";
      drops += e.at("name") == "drop";
    }
  }
  const flow::PipelineCounters k = pipe.counters();
  EXPECT_EQ(frame_box.size(), k.completed);
  for (const auto& e : j.at("traceEvents")) {
    if (e.at("ph") != "X" || e.at("cat") != "stage") continue;
    ++stage_spans;
    const Box& f = frame_box.at(e.at("args").at("frame_id").get<std::uint64_t>());
    const double ts = e.at("ts");
    const double end = ts + e.at("dur").get<double>();
    EXPECT_EQ(e.at("tid").get<int>(), f.tid);
    EXPECT_GE(ts, f.ts - 0.002);
    EXPECT_LE(end, f.end + 0.002);
  }
  EXPECT_GT(stage_spans, 0);
  EXPECT_EQ(static_cast<std::uint64_t>(errors), k.errors);
  EXPECT_GT(errors, 0);
  EXPECT_EQ(static_cast<std::uint64_t>(drops), k.dropped);
}

}  // namespace
}  // namespace hullcap
