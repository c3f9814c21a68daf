#include "runtime/poses/poses_io.hpp"

#include "runtime/core/error.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>

namespace hullcap {

using ojson = nlohmann::ordered_json;

std::string_view to_string(TrackState s) {
  switch (s) {
    case TrackState::kInit:
      return "init";
    case TrackState::kTracking:
      return "tracking";
    case TrackState::kLost:
      return "lost";
  }
  return "lost";
}

TrackState parse_track_state(std::string_view s) {
  if (s == "init") return TrackState::kInit;
  if (s == "tracking") return TrackState::kTracking;
  if (s == "lost") return TrackState::kLost;
  throw Error(fmt::format("state '{}' is not one of init, tracking, lost", s));
}

namespace {

double round_um(double v) { return std::round(v * 1e6) / 1e6; }

ojson joints_json(const Joints15& joints) {
  ojson j = ojson::object();
  for (int i = 0; i < kNumJoints; ++i) {
    const auto& p = joints[static_cast<std::size_t>(i)];
    j[std::string(kJointNames[static_cast<std::size_t>(i)])] = {round_um(p.x()), round_um(p.y()),
                                                                round_um(p.z())};
  }
  return j;
}

const nlohmann::json& field(const nlohmann::json& j, const char* name, const std::string& where) {
  const auto it = j.find(name);
  if (it == j.end()) throw Error(fmt::format("{}: missing field '{}'", where, name));
  return *it;
}

Joints15 parse_joints(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object()) throw Error(fmt::format("{}: 'joints' must be an object", where));
  Joints15 out = zero_joints();
  for (int i = 0; i < kNumJoints; ++i) {
    const std::string name(kJointNames[static_cast<std::size_t>(i)]);
    const auto it = j.find(name);
    if (it == j.end()) throw Error(fmt::format("{}: joints: missing joint '{}'", where, name));
    if (!it->is_array() || it->size() != 3 || !(*it)[0].is_number() || !(*it)[1].is_number() ||
        !(*it)[2].is_number()) {
      throw Error(fmt::format("{}: joints.{}: expected [x, y, z] numbers", where, name));
    }
    out[static_cast<std::size_t>(i)] = {(*it)[0].get<double>(), (*it)[1].get<double>(),
                                        (*it)[2].get<double>()};
  }
  return out;
}

nlohmann::json parse_object(const std::string& line, const std::string& where) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(line);
  } catch (const nlohmann::json::exception& e) {
    throw Error(fmt::format("{}: not valid JSON: {}", where, e.what()));
  }
  if (!j.is_object()) throw Error(fmt::format("{}: expected a JSON object", where));
  return j;
}

template <typename Record, typename Parse>
std::vector<Record> read_lines(const std::filesystem::path& file, Parse parse) {
  std::ifstream in(file);
  if (!in) throw Error(fmt::format("{}: cannot open", file.string()));
  std::vector<Record> out;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    out.push_back(parse(line, fmt::format("{}:{}", file.string(), n)));
  }
  return out;
}

}  // namespace

std::string to_json_line(const PoseRecord& r) {
  ojson j;
  j["frame"] = r.frame;
  j["t"] = round_um(r.t);
  j["state"] = std::string(to_string(r.state));
  j["joints"] = r.has_joints ? joints_json(r.joints) : ojson(nullptr);
  ojson tracked = ojson::object();
  for (int i = 0; i < kNumJoints; ++i) {
    tracked[std::string(kJointNames[static_cast<std::size_t>(i)])] =
        r.has_joints && r.tracked[static_cast<std::size_t>(i)];
  }
  j["tracked"] = tracked;
  return j.dump();
}

PoseRecord parse_pose_line(const std::string& line, const std::string& where) {
  const nlohmann::json j = parse_object(line, where);
  PoseRecord r;
  // field() names the line itself; the state's own parse does not.
  const auto& frame = field(j, "frame", where);
  const auto& time = field(j, "t", where);
  const auto& state = field(j, "state", where);
  try {
    r.frame = frame.get<int>();
    r.t = time.get<double>();
    r.state = parse_track_state(state.get<std::string>());
  } catch (const nlohmann::json::type_error& e) {
    throw Error(fmt::format("{}: wrong type: {}", where, e.what()));
  } catch (const Error& e) {
    throw Error(fmt::format("{}: {}", where, e.what()));
  }
  const auto& joints = field(j, "joints", where);
  r.has_joints = !joints.is_null();
  if (r.has_joints) r.joints = parse_joints(joints, where);
  if (const auto it = j.find("tracked"); it != j.end() && it->is_object()) {
    for (int i = 0; i < kNumJoints; ++i) {
      const auto t = it->find(std::string(kJointNames[static_cast<std::size_t>(i)]));
      r.tracked[static_cast<std::size_t>(i)] = t != it->end() && t->is_boolean() && t->get<bool>();
    }
  } else {
    r.tracked.fill(r.has_joints && r.state == TrackState::kTracking);
  }
  return r;
}

std::vector<PoseRecord> read_poses(const std::filesystem::path& file) {
  return read_lines<PoseRecord>(file, parse_pose_line);
}

std::string to_json_line(const TruthRecord& r) {
  ojson j;
  j["frame"] = r.frame;
  j["t"] = round_um(r.t);
  j["joints"] = joints_json(r.joints);
  j["in_volume"] = r.in_volume;
  return j.dump();
}

TruthRecord parse_truth_line(const std::string& line, const std::string& where) {
  const nlohmann::json j = parse_object(line, where);
  TruthRecord r;
  try {
    r.frame = field(j, "frame", where).get<int>();
    r.t = field(j, "t", where).get<double>();
    if (const auto it = j.find("in_volume"); it != j.end()) r.in_volume = it->get<bool>();
  } catch (const nlohmann::json::type_error& e) {
    throw Error(fmt::format("{}: wrong type: {}", where, e.what()));
  }
  r.joints = parse_joints(field(j, "joints", where), where);
  return r;
}

std::vector<TruthRecord> read_truth(const std::filesystem::path& file) {
  return read_lines<TruthRecord>(file, parse_truth_line);
}

}  // namespace hullcap
