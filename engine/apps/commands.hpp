#pragma once
// Subcommands of the `arap` tool. Each registers itself on the CLI11 app and, when chosen, sets
// `run`, which returns the exit status: 0 success, 2 bad input, 1 internal failure.
#include <functional>
#include <string>
#include <string_view>

#include <CLI/CLI.hpp>

namespace app {

struct CommandRunner {
  std::function<int()> run;
};

void registerDeform(CLI::App& app, CommandRunner& runner);
void registerCheck(CLI::App& app, CommandRunner& runner);
void registerBench(CLI::App& app, CommandRunner& runner);
void registerExample(CLI::App& app, CommandRunner& runner);
void registerTetrahedralize(CLI::App& app, CommandRunner& runner);
void registerRender(CLI::App& app, CommandRunner& runner);  // only in Vulkan builds
void registerEdit(CLI::App& app, CommandRunner& runner);    // only in editor builds

/// Adds `--trace FILE.json` to `cmd`: where runTraced writes the command's trace.
void addTraceOption(CLI::App* cmd, std::string& path);
/// Runs `run` inside a span named `name`, recording a Chrome trace into `path` (none when empty).
/// A trace that cannot be written turns a success into exit status 2.
int runTraced(const std::string& path, const char* name, const std::function<int()>& run);

/// `text` fit for one line of a terminal: control bytes, C1 controls and bytes that are not
/// UTF-8 escaped (\n, \x1b, \xff), runs of more than 24 digits shortened, and the whole cut
/// at 1000 bytes ("...").
std::string printable(std::string_view text);

/// Prints "error: <message>" on stderr, made printable, and returns 2 (bad input).
int badInput(const std::string& message);
/// Prints "error: <message>" on stderr, made printable, and returns 1 (internal failure).
int internalFailure(const std::string& message);

}  // namespace app
