// `arap example DIR`: writes the project's own default meshes and a scenario for each, so the
// tools can be tried without any downloaded data: the tube bent (spokes), a tetrahedral bar bent
// by the same rule (one rotation per tetrahedron: the elements energy) and a flat L whose arm is
// dragged and turned in its plane (dimension 2).
#include <cstdio>
#include <filesystem>
#include <utility>
#include <vector>

#include "arap/generate.hpp"
#include "arap/mesh_io.hpp"
#include "arap/scenario.hpp"
#include "commands.hpp"

namespace app {

namespace {

// The L's arm end dragged up and turned 30° in the plane; the leg's top end is fixed.
arap::Scenario makeLDrag(const arap::Mesh& l) {
  arap::Scenario s;
  s.name = "l_drag";
  s.mesh = "l_shape.obj";
  s.energy = arap::EnergyType::Elements;
  s.dimension = 2;
  s.iterations = 100;
  arap::HandleGroup handle;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (Eigen::Index v = 0; v < l.positions.rows(); ++v) {
    if (l.positions(v, 1) >= 1.9) s.constraints.fixed.push_back(static_cast<std::uint32_t>(v));
    if (l.positions(v, 0) >= 1.9) {
      handle.vertices.push_back(static_cast<std::uint32_t>(v));
      centroid += l.positions.row(v).transpose();
    }
  }
  handle.transform.translate = Eigen::Vector3d(-0.3, 0.6, 0.0);
  handle.transform.axis = Eigen::Vector3d::UnitZ();
  handle.transform.degrees = 30;
  handle.transform.pivot = centroid / static_cast<double>(handle.vertices.size());
  s.constraints.handles.push_back(std::move(handle));
  return s;
}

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

  const arap::Mesh bar = arap::makeTetBar();
  arap::Scenario barBend = arap::makeBendScenario(bar);
  barBend.name = "bar_bend";
  barBend.mesh = "bar.mesh";
  barBend.energy = arap::EnergyType::Elements;

  const arap::Mesh l = arap::makePlanarL();
  arap::Scenario lDrag = makeLDrag(l);

  // Every file or none.
  std::vector<arap::OutputFile> files;
  for (const auto& [name, mesh] :
       {std::pair{"tube.obj", &tube}, std::pair{"bar.mesh", &bar}, std::pair{"l_shape.obj", &l}}) {
    auto text = arap::formatMesh(dir / name, *mesh);
    if (!text) return badInput(text.error().message);
    files.push_back({dir / name, std::move(*text)});
  }
  for (const arap::Scenario* s : {&bend, &barBend, &lDrag})
    files.push_back({dir / (s->name + ".json"), arap::toJson(*s)});
  if (auto w = arap::writeFilesAtomically(files); !w) return badInput(w.error().message);
  for (const auto& file : files) std::printf("wrote %s\n", file.path.c_str());
  return 0;
}

}  // namespace

void registerExample(CLI::App& app, CommandRunner& runner) {
  auto dir = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand("example",
                                     "Write the built-in meshes (tube, tetrahedral bar, flat L) "
                                     "and a scenario for each");
  cmd->add_option("dir", *dir,
                  "folder to write tube.obj, bar.mesh, l_shape.obj and their scenarios into")
      ->required();
  cmd->callback([dir, &runner] { runner.run = [dir] { return runExample(*dir); }; });
}

}  // namespace app
