// Tracker options by name, for command lines (`hullcap run --tracker-set`,
// `hullcap-track-take --set`) and tuning scripts.
#pragma once

#include "actors/tracking/tracker.hpp"

#include <string>
#include <string_view>
#include <vector>

namespace hullcap {

// Applies "name=value" (a TrackerOptions field; ratios are of L_stat, flags
// take 0/1). Throws hullcap::Error naming the assignment and what was
// expected. The options are not checked here: Tracker's constructor does.
void set_tracker_option(TrackerOptions& options, std::string_view assignment);

// The names set_tracker_option accepts, sorted.
std::vector<std::string> tracker_option_names();

}  // namespace hullcap
