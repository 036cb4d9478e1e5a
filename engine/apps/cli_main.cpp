// The `arap` command-line tool: deform, check, tetrahedralize, render, bench, edit.
#include <cstdio>
#include <exception>
#include <filesystem>
#include <iostream>
#include <string>
#include <string_view>

#include "arap/file_io.hpp"
#include "arap/trace.hpp"
#include "commands.hpp"

namespace app {

namespace {

// Length of a well-formed UTF-8 sequence starting at text[i] (a printable character beyond
// ASCII), or 0: a stray or overlong byte, a surrogate, or a C1 control (U+0080..U+009F, which
// some terminals act on like ESC).
std::size_t utf8Length(std::string_view text, std::size_t i) {
  const auto byte = [&](std::size_t k) { return static_cast<unsigned char>(text[k]); };
  const unsigned char lead = byte(i);
  std::size_t length = lead >= 0xF0 && lead <= 0xF4   ? 4
                       : lead >= 0xE0 && lead <= 0xEF ? 3
                       : lead >= 0xC2 && lead <= 0xDF ? 2
                                                      : 0;
  if (length == 0 || i + length > text.size()) return 0;
  for (std::size_t k = 1; k < length; ++k)
    if ((byte(i + k) & 0xC0) != 0x80) return 0;
  const unsigned char second = byte(i + 1);
  if (lead == 0xC2 && second < 0xA0) return 0;   // C1 controls
  if (lead == 0xE0 && second < 0xA0) return 0;   // overlong
  if (lead == 0xED && second >= 0xA0) return 0;  // surrogates
  if (lead == 0xF0 && second < 0x90) return 0;   // overlong
  if (lead == 0xF4 && second >= 0x90) return 0;  // beyond U+10FFFF
  return length;
}

}  // namespace

std::string printable(std::string_view text) {
  constexpr std::size_t kMaxLength = 1000;  // bytes shown; a message is one line, not a dump
  constexpr std::size_t kMaxDigits = 24;    // a longer run of digits is shortened
  std::string out;
  std::size_t i = 0;
  while (i < text.size() && out.size() < kMaxLength) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c >= '0' && c <= '9') {
      std::size_t end = i;
      while (end < text.size() && text[end] >= '0' && text[end] <= '9') ++end;
      if (end - i > kMaxDigits) {
        out.append(text.substr(i, 12));
        out.append("...(" + std::to_string(end - i) + " digits)");
      } else {
        out.append(text.substr(i, end - i));
      }
      i = end;
      continue;
    }
    if (c >= 0x20 && c < 0x7F) {
      out.push_back(static_cast<char>(c));
      ++i;
      continue;
    }
    if (const std::size_t length = c >= 0x80 ? utf8Length(text, i) : 0; length > 0) {
      out.append(text.substr(i, length));
      i += length;
      continue;
    }
    static constexpr char kHex[] = "0123456789abcdef";
    if (c == '\n') {
      out.append("\\n");
    } else if (c == '\r') {
      out.append("\\r");
    } else if (c == '\t') {
      out.append("\\t");
    } else {
      out.append("\\x");
      out.push_back(kHex[c >> 4]);
      out.push_back(kHex[c & 15]);
    }
    ++i;
  }
  if (i < text.size()) out.append("...");
  return out;
}

int badInput(const std::string& message) {
  std::cerr << "error: " << printable(message) << '\n';
  return 2;
}

int internalFailure(const std::string& message) {
  std::cerr << "error: " << printable(message) << '\n';
  return 1;
}

void addTraceOption(CLI::App* cmd, std::string& path) {
  cmd->add_option("--trace", path,
                  "write a Chrome trace-event file (JSON) of this run: open it in the Perfetto UI "
                  "or chrome://tracing");
}

int runTraced(const std::string& path, const char* name, const std::function<int()>& run) {
  if (path.empty()) return run();
  // A trace that could not be written is found out before a long run, not after it.
  const std::filesystem::path target(path);
  if (auto ok = arap::checkDestination(target); !ok)
    return badInput("--trace: " + ok.error().message);
  if (const auto folder = target.parent_path();
      !folder.empty() && !std::filesystem::is_directory(folder))
    return badInput("--trace " + path + ": no folder " + folder.string());
  arap::trace::start();
  int status = 0;
  {
    arap::trace::Scope scope(name, "command");
    status = run();
  }
  auto written = arap::trace::finish(path);
  if (!written && status == 0) return badInput(written.error().message);
  return status;
}

}  // namespace app

int main(int argc, char** argv) {
  // A write cut short by Ctrl-C or a kill leaves no temporary file behind.
  arap::removeTemporaryFilesOnSignals();
  CLI::App cli{"As-rigid-as-possible surface deformation", "arap"};
  cli.require_subcommand(1);
  app::CommandRunner runner;
  app::registerDeform(cli, runner);
  app::registerCheck(cli, runner);
  app::registerBench(cli, runner);
  app::registerExample(cli, runner);
  app::registerTetrahedralize(cli, runner);
#ifdef ARAP_WITH_RENDER
  app::registerRender(cli, runner);
#endif
#ifdef ARAP_WITH_EDITOR
  app::registerEdit(cli, runner);
#endif
  try {
    cli.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return cli.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return cli.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "error: " << app::printable(e.what()) << " (see arap --help)\n";
    return 2;
  }
  try {
    return runner.run ? runner.run() : app::badInput("no command given");
  } catch (const std::exception& e) {
    return app::internalFailure(e.what());
  }
}
