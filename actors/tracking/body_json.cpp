#include "actors/tracking/body_json.hpp"

#include "runtime/core/error.hpp"

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <utility>

namespace hullcap {
namespace {

constexpr std::pair<const char*, double Anthropometry::*> kFields[] = {
    {"stature", &Anthropometry::stature},
    {"head_radius", &Anthropometry::head_radius},
    {"torso_length", &Anthropometry::torso_length},
    {"torso_radius", &Anthropometry::torso_radius},
    {"forearm", &Anthropometry::forearm},
    {"arm", &Anthropometry::arm},
    {"thigh", &Anthropometry::thigh},
    {"calf", &Anthropometry::calf},
    {"reach", &Anthropometry::reach},
    {"shoulder_half_width", &Anthropometry::shoulder_half_width},
    {"shoulder_drop", &Anthropometry::shoulder_drop},
    {"hand_to_elbow", &Anthropometry::hand_to_elbow},
    {"pelvis_drop", &Anthropometry::pelvis_drop},
    {"hip_drop", &Anthropometry::hip_drop},
    {"crotch_drop", &Anthropometry::crotch_drop},
    {"foot_reach", &Anthropometry::foot_reach},
};

// Signed fields (metres, in [-1, 1]); optional: a body file written before
// them reads as 0.
constexpr std::pair<const char*, double Anthropometry::*> kSignedFields[] = {
    {"hip_forward", &Anthropometry::hip_forward},
};

// Optional fields (metres, in [0, 1]): a body file written before them
// reads as 0 (not measured).
constexpr std::pair<const char*, double Anthropometry::*> kOptionalFields[] = {
    {"neck_drop", &Anthropometry::neck_drop},
};

// A field's number, in [lo, hi] metres; the error names where and the field.
double field_value(const nlohmann::json& value, const std::string& where, const char* name,
                   double lo, double hi) {
  if (!value.is_number()) {
    throw Error(fmt::format("{}: field '{}' must be a number (metres), got {}", where, name,
                            value.type_name()));
  }
  const double v = value.get<double>();
  if (!std::isfinite(v) || v < lo || v > hi) {
    throw Error(
        fmt::format("{}: field '{}' must be in [{}, {}] m, got {}", where, name, lo, hi, v));
  }
  return v;
}

}  // namespace

nlohmann::ordered_json to_json(const Anthropometry& body) {
  nlohmann::ordered_json j;
  for (const auto& [name, member] : kFields) j[name] = body.*member;
  for (const auto& [name, member] : kSignedFields) j[name] = body.*member;
  for (const auto& [name, member] : kOptionalFields) j[name] = body.*member;
  return j;
}

Anthropometry anthropometry_from_json(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object()) throw Error(fmt::format("{}: expected a JSON object of body fields", where));
  Anthropometry body;
  for (const auto& [name, member] : kFields) {
    const auto it = j.find(name);
    if (it == j.end()) throw Error(fmt::format("{}: missing field '{}' (metres)", where, name));
    body.*member = field_value(*it, where, name, 0, 10);
  }
  for (const auto& [name, member] : kSignedFields) {
    const auto it = j.find(name);
    if (it != j.end()) body.*member = field_value(*it, where, name, -1, 1);
  }
  for (const auto& [name, member] : kOptionalFields) {
    const auto it = j.find(name);
    if (it != j.end()) body.*member = field_value(*it, where, name, 0, 1);
  }
  if (!(body.stature > 0)) throw Error(fmt::format("{}: field 'stature' must be > 0 m", where));
  return body;
}

Anthropometry read_body_file(const std::filesystem::path& file) {
  const std::string where = file.string();
  std::ifstream in(file, std::ios::binary);
  if (!in) throw Error(fmt::format("{}: cannot read the body file", where));
  std::stringstream ss;
  ss << in.rdbuf();
  const nlohmann::json j = nlohmann::json::parse(ss.str(), nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) throw Error(fmt::format("{}: not JSON", where));
  if (j.is_object() && j.contains("body_pass")) {
    // A replay's summary.json.
    const nlohmann::json& bp = j["body_pass"];
    if (!bp.is_object() || !bp.contains("body") || bp["body"].is_null()) {
      throw Error(fmt::format("{}: its body pass measured no body (nobody was tracked in that run)",
                              where));
    }
    return anthropometry_from_json(bp["body"], where + " body_pass.body");
  }
  if (j.is_object() && j.contains("known_body")) {
    // The summary.json of a run that was itself given a body.
    return anthropometry_from_json(j["known_body"], where + " known_body");
  }
  if (j.is_object() && j.contains("latency")) {
    throw Error(fmt::format(
        "{}: a summary.json without a measured body (a live run, or --no-body-pass)", where));
  }
  return anthropometry_from_json(j, where);
}

}  // namespace hullcap
