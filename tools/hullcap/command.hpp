// Sub-command registry of the `hullcap` program. Each cmd_<name>.cpp defines
// a registrar: HULLCAP_COMMAND(name) { add options to `app`, return the runner }.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <string>
#include <vector>

namespace hullcap::cli {

// Runs the sub-command after parsing; returns the process exit code.
using Runner = std::function<int()>;
// Adds the sub-command's options to `app` (already named) and returns its runner.
using Setup = std::function<Runner(CLI::App& app)>;

struct CommandInfo {
  std::string name;
  std::string description;
  Setup setup;
};

std::vector<CommandInfo>& registry();

struct Registrar {
  Registrar(std::string name, std::string description, Setup setup);
};

}  // namespace hullcap::cli

#define HULLCAP_CONCAT_INNER(a, b) a##b
#define HULLCAP_CONCAT(a, b) HULLCAP_CONCAT_INNER(a, b)
// Usage: HULLCAP_COMMAND("stress", "what it does", [](CLI::App& app) -> Runner { ... });
#define HULLCAP_COMMAND(name, description, setup)                                    \
  static const ::hullcap::cli::Registrar HULLCAP_CONCAT(hullcap_command_, __LINE__)( \
      name, description, setup)
