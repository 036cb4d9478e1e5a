// `arap example`: every mesh and scenario it writes deforms with `arap deform`: the tube, the
// tetrahedral bar (elements energy, written back as a volume) and the flat L (dimension 2).
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "arap/mesh_io.hpp"
#include "arap/scenario.hpp"
#include "arap/test_support.hpp"

namespace {

std::string quote(const std::filesystem::path& path) {
  std::string quoted = path.string();
  quoted.insert(0, 1, '\'');
  quoted.push_back('\'');
  return quoted;
}

// Deforms `name`.json from `dir` into `output`; returns the deformed mesh.
arap::Mesh deform(const test::TempDir& dir, const std::string& name, const std::string& output) {
  const test::CliResult r =
      test::runCli("deform " + quote(dir / (name + ".json")) + " -o " + quote(dir / output));
  EXPECT_EQ(r.status, 0) << r.err;
  arap::Result<arap::Mesh> mesh = arap::readMesh(dir / output);
  EXPECT_TRUE(mesh.ok()) << (mesh.ok() ? "" : mesh.error().message);
  return mesh.ok() ? std::move(*mesh) : arap::Mesh{};
}

// Handle vertices on their targets, to round-off.
void expectOnTargets(const test::TempDir& dir, const std::string& name, const arap::Mesh& rest,
                     const arap::Mesh& pose) {
  arap::Result<arap::Scenario> s = arap::loadScenario(dir / (name + ".json"));
  ASSERT_TRUE(s.ok());
  ASSERT_EQ(pose.vertexCount(), rest.vertexCount());
  for (const arap::HandleGroup& h : s->constraints.handles)
    for (std::uint32_t v : h.vertices) {
      const Eigen::Vector3d target = h.transform.apply(rest.positions.row(v).transpose());
      EXPECT_LT((pose.positions.row(v).transpose() - target).norm(), 1e-9) << name << " " << v;
    }
}

TEST(CliExample, EveryExampleDeforms) {
  test::TempDir dir;
  const test::CliResult r = test::runCli("example " + quote(dir.path()));
  ASSERT_EQ(r.status, 0) << r.err;

  arap::Result<arap::Mesh> bar = arap::readMesh(dir / "bar.mesh");
  ASSERT_TRUE(bar.ok() && bar->isVolume());
  const arap::Mesh barPose = deform(dir, "bar_bend", "bar_out.mesh");
  EXPECT_EQ(barPose.tetrahedra, bar->tetrahedra);  // written back as the same volume
  expectOnTargets(dir, "bar_bend", *bar, barPose);

  arap::Result<arap::Mesh> l = arap::readMesh(dir / "l_shape.obj");
  ASSERT_TRUE(l.ok());
  const arap::Mesh lPose = deform(dir, "l_drag", "l_out.obj");
  expectOnTargets(dir, "l_drag", *l, lPose);
  EXPECT_EQ(lPose.positions.col(2).cwiseAbs().maxCoeff(), 0.0);  // it stays in its plane

  arap::Result<arap::Mesh> tube = arap::readMesh(dir / "tube.obj");
  ASSERT_TRUE(tube.ok());
  expectOnTargets(dir, "tube_bend", *tube, deform(dir, "tube_bend", "tube_out.ply"));
}

}  // namespace
