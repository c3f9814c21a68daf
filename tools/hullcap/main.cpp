// hullcap: real-time markerless full-body motion capture. Entry point: parses
// the global options, dispatches to the registered sub-command.
#include "runtime/core/error.hpp"
#include "tools/hullcap/command.hpp"

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdio>
#include <exception>
#include <map>

int main(int argc, char** argv) {
  using hullcap::cli::registry;
  CLI::App app{
      "hullcap: markerless full-body motion capture from three or more calibrated cameras"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("hullcap 0.1.0"));
  std::string log_level = "info";
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error, off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}));

  auto& commands = registry();
  std::sort(commands.begin(), commands.end(),
            [](const auto& a, const auto& b) { return a.name < b.name; });
  // A name with a space ("bench carve") is a sub-command of a group ("bench").
  std::map<CLI::App*, hullcap::cli::Runner> runners;
  std::map<std::string, CLI::App*> groups;
  for (const auto& c : commands) {
    CLI::App* parent = &app;
    std::string leaf = c.name;
    if (const auto space = c.name.find(' '); space != std::string::npos) {
      const std::string group = c.name.substr(0, space);
      leaf = c.name.substr(space + 1);
      auto it = groups.find(group);
      if (it == groups.end()) {
        CLI::App* g =
            app.add_subcommand(group, group == "bench" ? "benchmarks that print figures" : group);
        g->require_subcommand(1);
        it = groups.emplace(group, g).first;
      }
      parent = it->second;
    }
    CLI::App* sub = parent->add_subcommand(leaf, c.description);
    runners[sub] = c.setup(*sub);
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }

  // Logs go to stderr so that stdout carries only results.
  auto logger = spdlog::stderr_color_mt("hullcap");
  spdlog::set_default_logger(logger);
  spdlog::set_level(spdlog::level::from_str(log_level));
  spdlog::set_pattern("[%H:%M:%S.%e] [%^%l%$] %v");

  for (auto& [sub, run] : runners) {
    if (sub->parsed()) {
      try {
        return run();
      } catch (const hullcap::Error& e) {
        spdlog::error("{}", e.what());
        return 1;
      } catch (const std::exception& e) {
        spdlog::critical("internal error: {}", e.what());
        return 3;
      }
    }
  }
  return 2;
}
