// `arap check MESH [--json]`: reads a mesh and prints what matters before deforming it.
#include <iostream>
#include <memory>
#include <string>

#include "arap/mesh_check.hpp"
#include "arap/mesh_io.hpp"
#include "commands.hpp"

namespace app {
namespace {

struct CheckArgs {
  std::string mesh;
  bool json = false;
};

int runCheck(const CheckArgs& args) {
  arap::Result<arap::Mesh> mesh = arap::readMesh(args.mesh);
  if (!mesh) return badInput(mesh.error().message);
  const arap::MeshReport report = arap::checkMesh(*mesh);
  // A mesh that reads is a success even when the report lists problems: the report is the
  // answer, and scripts read its numbers rather than the exit status.
  if (args.json) {
    std::cout << arap::toJson(report) << '\n';
  } else {
    std::cout << arap::toText(report);
  }
  std::cout.flush();
  return std::cout ? 0 : internalFailure("cannot write the report to stdout");
}

}  // namespace

void registerCheck(CLI::App& app, CommandRunner& runner) {
  auto args = std::make_shared<CheckArgs>();
  CLI::App* cmd = app.add_subcommand("check", "Read a mesh and report its topology and quality");
  cmd->add_option("mesh", args->mesh, "mesh file (.obj, .ply, .off or .stl)")->required();
  cmd->add_flag("--json", args->json, "print the report as JSON");
  cmd->callback([args, &runner] { runner.run = [args] { return runCheck(*args); }; });
}

}  // namespace app
