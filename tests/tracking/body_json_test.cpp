#include "actors/tracking/body_json.hpp"
#include "runtime/core/error.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace hullcap {
namespace {

Anthropometry some_body() {
  Anthropometry b;
  b.stature = 1.62;
  b.head_radius = 0.13;
  b.torso_length = 0.61;
  b.torso_radius = 0.14;
  b.forearm = 0.27;
  b.arm = 0.29;
  b.thigh = 0.36;
  b.calf = 0.42;
  b.reach = 0.81;
  b.shoulder_half_width = 0.19;
  b.shoulder_drop = 0.12;
  b.hand_to_elbow = 0.23;
  b.pelvis_drop = 0.45;
  b.hip_drop = 0.49;
  b.crotch_drop = 0.6;
  b.foot_reach = 0.11;
  b.hip_forward = -0.02;
  b.neck_drop = 0.07;
  return b;
}

std::filesystem::path write(const std::string& name, const std::string& text) {
  const auto p = std::filesystem::temp_directory_path() / ("hullcap_body_" + name);
  std::ofstream(p, std::ios::binary) << text;
  return p;
}

std::string error_of(const std::filesystem::path& p) {
  try {
    (void)read_body_file(p);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(BodyJson, RoundTripsEveryField) {
  const Anthropometry b = some_body();
  const Anthropometry r = anthropometry_from_json(to_json(b), "test");
  EXPECT_EQ(to_json(r), to_json(b));
  EXPECT_EQ(r.crotch_drop, 0.6);
  EXPECT_EQ(r.foot_reach, 0.11);
  EXPECT_EQ(r.hip_forward, -0.02);
  EXPECT_EQ(r.neck_drop, 0.07);
  // A bare body file, and a summary.json's body pass.
  EXPECT_EQ(to_json(read_body_file(write("bare.json", to_json(b).dump()))), to_json(b));
  nlohmann::json summary;
  summary["frames"] = 40;
  summary["body_pass"] = {{"frames", 12}, {"body", to_json(b)}};
  EXPECT_EQ(to_json(read_body_file(write("summary.json", summary.dump()))), to_json(b));
  // The summary of a run that was given the body.
  nlohmann::json given;
  given["latency"] = nlohmann::json::object();
  given["known_body"] = to_json(b);
  EXPECT_EQ(to_json(read_body_file(write("given.json", given.dump()))), to_json(b));
}

TEST(BodyJson, ReadsABodyFileWrittenBeforeTheSignedFieldsAsZero) {
  nlohmann::json j = to_json(some_body());
  j.erase("hip_forward");
  j.erase("neck_drop");
  const Anthropometry r = read_body_file(write("older.json", j.dump()));
  EXPECT_EQ(r.hip_forward, 0);
  EXPECT_EQ(r.neck_drop, 0);  // not measured: B from head_joint_ratio
  EXPECT_EQ(r.foot_reach, 0.11);
}

TEST(BodyJson, BadFilesNameTheFileAndTheField) {
  nlohmann::json j = to_json(some_body());
  j.erase("calf");
  std::string e = error_of(write("missing.json", j.dump()));
  EXPECT_NE(e.find("hullcap_body_missing.json"), std::string::npos) << e;
  EXPECT_NE(e.find("missing field 'calf'"), std::string::npos) << e;

  j = to_json(some_body());
  j["arm"] = "long";
  e = error_of(write("type.json", j.dump()));
  EXPECT_NE(e.find("field 'arm' must be a number"), std::string::npos) << e;

  j = to_json(some_body());
  j["thigh"] = -0.3;
  e = error_of(write("negative.json", j.dump()));
  EXPECT_NE(e.find("field 'thigh' must be in [0, 10] m"), std::string::npos) << e;

  j = to_json(some_body());
  j["hip_forward"] = 1.5;
  e = error_of(write("forward.json", j.dump()));
  EXPECT_NE(e.find("field 'hip_forward' must be in [-1, 1] m"), std::string::npos) << e;
  j["hip_forward"] = "ahead";
  e = error_of(write("forward_type.json", j.dump()));
  EXPECT_NE(e.find("field 'hip_forward' must be a number"), std::string::npos) << e;

  j = to_json(some_body());
  j["neck_drop"] = 2;
  e = error_of(write("neck.json", j.dump()));
  EXPECT_NE(e.find("field 'neck_drop' must be in [0, 1] m"), std::string::npos) << e;

  j = to_json(some_body());
  j["stature"] = 0;
  e = error_of(write("stature.json", j.dump()));
  EXPECT_NE(e.find("'stature' must be > 0"), std::string::npos) << e;

  e = error_of(write("text.json", "stature: 1.7"));
  EXPECT_NE(e.find("not JSON"), std::string::npos) << e;
  e = error_of(write("array.json", "[1.7]"));
  EXPECT_NE(e.find("expected a JSON object"), std::string::npos) << e;
  e = error_of("/nonexistent/summary.json");
  EXPECT_NE(e.find("/nonexistent/summary.json: cannot read"), std::string::npos) << e;

  // A run's summary whose body pass tracked nobody, and one without a pass.
  e = error_of(
      write("nobody.json", R"({"frames": 10, "body_pass": {"frames": 10, "body": null}})"));
  EXPECT_NE(e.find("measured no body"), std::string::npos) << e;
  e = error_of(write("live.json", R"({"mode": "live", "latency": {}})"));
  EXPECT_NE(e.find("without a measured body"), std::string::npos) << e;
  j = to_json(some_body());
  j.erase("hip_drop");
  nlohmann::json summary;
  summary["body_pass"] = {{"body", j}};
  e = error_of(write("partial.json", summary.dump()));
  EXPECT_NE(e.find("body_pass.body: missing field 'hip_drop'"), std::string::npos) << e;
}

}  // namespace
}  // namespace hullcap
