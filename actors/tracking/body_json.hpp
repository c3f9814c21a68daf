// The tracker's body dimensions as JSON, so that a body measured by one run
// (a replay's body pass: summary.json "body_pass" / "body") can start the
// tracks of another, live or replayed, of the same performer.
#pragma once

#include "actors/tracking/tracker.hpp"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>

namespace hullcap {

// Every field of the body, in metres.
nlohmann::ordered_json to_json(const Anthropometry& body);

// An object with every field of Anthropometry (numbers in metres, stature
// > 0 and none negative). Throws hullcap::Error naming `where` and the field.
Anthropometry anthropometry_from_json(const nlohmann::json& j, const std::string& where);

// Reads a body file: a run's summary.json (its body_pass.body) or an object
// of the fields themselves. Throws hullcap::Error naming the file.
Anthropometry read_body_file(const std::filesystem::path& file);

}  // namespace hullcap
