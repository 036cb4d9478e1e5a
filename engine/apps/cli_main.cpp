// The `arap` command-line tool: deform, check, render, bench, edit.
#include <cstdio>
#include <exception>
#include <iostream>

#include "arap/trace.hpp"
#include "commands.hpp"

namespace app {

int badInput(const std::string& message) {
  std::cerr << "error: " << message << '\n';
  return 2;
}

int internalFailure(const std::string& message) {
  std::cerr << "error: " << message << '\n';
  return 1;
}

void addTraceOption(CLI::App* cmd, std::string& path) {
  cmd->add_option("--trace", path,
                  "write a Chrome trace-event file (JSON) of this run: open it in the Perfetto UI "
                  "or chrome://tracing");
}

int runTraced(const std::string& path, const char* name, const std::function<int()>& run) {
  if (path.empty()) return run();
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
  CLI::App cli{"As-rigid-as-possible surface deformation", "arap"};
  cli.require_subcommand(1);
  app::CommandRunner runner;
  app::registerDeform(cli, runner);
  app::registerCheck(cli, runner);
  app::registerBench(cli, runner);
  app::registerExample(cli, runner);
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
    std::cerr << "error: " << e.what() << " (see arap --help)\n";
    return 2;
  }
  try {
    return runner.run ? runner.run() : app::badInput("no command given");
  } catch (const std::exception& e) {
    return app::internalFailure(e.what());
  }
}
