// `arap example DIR`: writes the project's own default mesh and a bend scenario for it, so the
// tools can be tried without any downloaded data.
#include <cstdio>
#include <filesystem>

#include "arap/mesh_io.hpp"
#include "arap/generate.hpp"
#include "arap/scenario.hpp"
#include "commands.hpp"

namespace app {

namespace {

int runExample(const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return badInput(dir.string() + ": cannot create the folder (" + ec.message() + ")");
  const arap::Mesh tube = arap::makeTube();
  arap::Scenario bend = arap::makeBendScenario(tube);
  bend.name = "tube_bend";
  bend.mesh = "tube.obj";
  bend.weights = arap::WeightType::CotanClamped;
  bend.iterations = 100;
  if (auto w = arap::writeMesh(dir / "tube.obj", tube); !w) return badInput(w.error().message);
  if (auto w = arap::writeFileAtomically(dir / "tube_bend.json", arap::toJson(bend)); !w)
    return badInput(w.error().message);
  std::printf("wrote %s and %s\n", (dir / "tube.obj").c_str(), (dir / "tube_bend.json").c_str());
  return 0;
}

}  // namespace

void registerExample(CLI::App& app, CommandRunner& runner) {
  auto dir = std::make_shared<std::string>();
  CLI::App* cmd =
      app.add_subcommand("example", "Write the built-in tube mesh and a bend scenario for it");
  cmd->add_option("dir", *dir, "folder to write tube.obj and tube_bend.json into")->required();
  cmd->callback([dir, &runner] { runner.run = [dir] { return runExample(*dir); }; });
}

}  // namespace app
