// `arap edit [MESH | SCENARIO.json]`: the interactive editor, or a scripted session with
// --replay (events played through the same input handlers, then exit).
#include <cstdio>
#include <memory>
#include <string>

#include "arap/mesh_io.hpp"
#include "commands.hpp"
#include "engine/ui/editor.hpp"

namespace app {

namespace {

struct EditArgs {
  std::string input;
  std::string meshRoot;
  std::string replay;
  std::string record;
  std::string profile;
  std::string autosave;
  std::string window;
  std::string backend = "cpu";
  int iterations = 4;
  std::string present;
  bool validation = false;
  std::string trace;
};

/// "1280x800" → width, height; false on anything else.
bool parseWindow(const std::string& text, std::uint32_t& width, std::uint32_t& height) {
  unsigned w = 0, h = 0;
  char x = 0, extra = 0;
  if (std::sscanf(text.c_str(), "%u%c%u%c", &w, &x, &h, &extra) != 3 || x != 'x') return false;
  if (w == 0 || h == 0 || w > 8192 || h > 8192) return false;
  width = w;
  height = h;
  return true;
}

int runEdit(const EditArgs& args) {
  engine::ui::EditorOptions options;
  options.input = args.input;
  options.meshRoot = args.meshRoot;
  options.replay = args.replay;
  options.record = args.record;
  options.profile = args.profile;
  if (!args.autosave.empty() && arap::lowerExtension(args.autosave) != ".json")
    return badInput("--autosave must name a .json file (the edit is autosaved as a scenario)");
  options.autosave = args.autosave;
  options.iterationsPerFrame = args.iterations;
  if (!args.present.empty() && args.present != "fifo" && args.present != "mailbox")
    return badInput("--present must be fifo or mailbox");
  options.present = args.present;
  options.validation = args.validation;
  if (args.backend != "cpu" && args.backend != "gpu" && args.backend != "auto")
    return badInput("--backend must be cpu, gpu or auto");
  options.backend = args.backend;
  if (!args.window.empty()) {
    if (!parseWindow(args.window, options.width, options.height))
      return badInput("--window must be WIDTHxHEIGHT, e.g. 1280x800");
    options.windowGiven = true;
  }
  auto result = engine::ui::runEditor(options);
  if (!result) return badInput(result.error().message);
  return 0;
}

}  // namespace

void registerEdit(CLI::App& app, CommandRunner& runner) {
  auto args = std::make_shared<EditArgs>();
  CLI::App* cmd = app.add_subcommand("edit", "Interactive ARAP editor (window), or a replay");
  cmd->add_option(
      "input", args->input,
      "mesh (OBJ, PLY, OFF, STL; a volume: .mesh, .node/.ele, .msh) or scenario (.json)");
  cmd->add_option("--mesh-root", args->meshRoot, "folder the scenario's mesh path is relative to");
  cmd->add_option("--replay", args->replay, "play this event script, then exit");
  cmd->add_option("--record", args->record, "write this session's events as a script");
  cmd->add_option("--profile", args->profile, "write per-frame timings (JSON)");
  cmd->add_option("--autosave", args->autosave,
                  "autosave the edit to this scenario, and offer it at start when the last run "
                  "using it did not exit cleanly (default: a file in the temporary folder; none "
                  "in a replay)");
  cmd->add_option("--window", args->window, "window size WIDTHxHEIGHT (default 1280x800)");
  cmd->add_option("--backend", args->backend, "local step: cpu, gpu or auto");
  cmd->add_option("--iterations", args->iterations,
                  "ignored (the solve runs on its own thread until converged); kept so that "
                  "older command lines still work")
      ->check(CLI::Range(0, 1000));
  cmd->add_option("--present", args->present,
                  "fifo or mailbox (default: fifo in a session, mailbox in a replay)");
  cmd->add_flag("--validation", args->validation, "Vulkan validation layer");
  addTraceOption(cmd, args->trace);
  cmd->callback([args, &runner] {
    runner.run = [args] { return runTraced(args->trace, "edit", [&] { return runEdit(*args); }); };
  });
}

}  // namespace app
