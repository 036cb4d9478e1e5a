#pragma once
// Subcommands of the `arap` tool. Each registers itself on the CLI11 app and, when chosen, sets
// `run`, which returns the exit status: 0 success, 2 bad input, 1 internal failure.
#include <functional>
#include <string>

#include <CLI/CLI.hpp>

namespace app {

struct CommandRunner {
  std::function<int()> run;
};

void registerDeform(CLI::App& app, CommandRunner& runner);
void registerCheck(CLI::App& app, CommandRunner& runner);
void registerBench(CLI::App& app, CommandRunner& runner);
void registerExample(CLI::App& app, CommandRunner& runner);
void registerRender(CLI::App& app, CommandRunner& runner);  // only in Vulkan builds
void registerEdit(CLI::App& app, CommandRunner& runner);    // only in editor builds

/// Prints "error: <message>" on stderr and returns 2 (bad input).
int badInput(const std::string& message);
/// Prints "error: <message>" on stderr and returns 1 (internal failure).
int internalFailure(const std::string& message);

}  // namespace app
