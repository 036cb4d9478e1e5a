// `arap tetrahedralize` (TetGen and Gmsh when installed; a stand-in program otherwise) and
// `arap check` on a volume.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include <sys/stat.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "arap/generate.hpp"
#include "arap/mesh_io.hpp"
#include "arap/test_support.hpp"
#include "arap/volume.hpp"

namespace {

std::string quote(const std::filesystem::path& path) {
  // Built in place: GCC 12 warns (-Wrestrict, wrongly) about "'" + string + "'".
  std::string quoted = path.string();
  quoted.insert(0, 1, '\'');
  quoted.push_back('\'');
  return quoted;
}

bool onPath(const std::string& program) {
  return std::system(("command -v " + program + " >/dev/null 2>&1").c_str()) == 0;
}

// A program named `name` in `dir` that prints `say` on stderr and exits with `status`.
void fakeTool(const test::TempDir& dir, const std::string& name, const std::string& say,
              int status) {
  const auto path = dir / name;
  test::writeText(path, "#!/bin/sh\necho '" + say + "' >&2\nexit " + std::to_string(status) + "\n");
  ::chmod(path.c_str(), 0755);
}

// Runs `tool` on a tube (a prism over a regular octagon) with a volume bound and checks what
// comes back: the prism's volume exactly, no tetrahedron over the bound where `strictBound`, the
// surface's vertices first in their order and at their positions, every volume format reading
// it back exactly, and `check`. `tets` gets the tetrahedron count.
void fillsTheTube(const std::string& tool, bool strictBound, double maxVolume,
                  std::size_t* tets = nullptr) {
  test::TempDir dir;
  const int sides = 8;
  const arap::Mesh tube = arap::makeTube(8, sides);
  ASSERT_TRUE(arap::writeMesh(dir / "tube.obj", tube).ok());
  const test::CliResult r =
      test::runCli("tetrahedralize " + quote(dir / "tube.obj") + " -o " + quote(dir / "tube.mesh") +
                   " --max-volume " + std::to_string(maxVolume) + " --tool " + tool);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("tetrahedra, " + tool), std::string::npos) << r.err;

  arap::Result<arap::Mesh> volume = arap::readMesh(dir / "tube.mesh");
  ASSERT_TRUE(volume.ok()) << volume.error().message;
  ASSERT_TRUE(volume->isVolume());
  ASSERT_GT(volume->positions.rows(), tube.positions.rows());
  EXPECT_EQ(volume->positions.topRows(tube.positions.rows()), tube.positions);
  const double r0 = 0.25;
  const double prism = 0.5 * sides * r0 * r0 * std::sin(2 * std::numbers::pi / sides) * 2.0;
  double sum = 0, largest = 0;
  for (Eigen::Index t = 0; t < volume->tetrahedra.rows(); ++t) {
    const double v = arap::sixSignedVolume(volume->positions, volume->tetrahedra, t) / 6;
    EXPECT_GT(v, 0) << "tetrahedron " << t;
    sum += v;
    largest = std::max(largest, v);
  }
  EXPECT_NEAR(sum, prism, 1e-9 * prism);
  if (strictBound) {
    EXPECT_LE(largest, maxVolume * (1 + 1e-9));
    EXPECT_GT(volume->tetCount(), std::size_t(prism / maxVolume));
  }

  for (const char* name : {"again.node", "again.msh", "again.mesh"}) {
    ASSERT_TRUE(arap::writeMesh(dir / name, *volume).ok());
    arap::Result<arap::Mesh> again = arap::readMesh(dir / name);
    ASSERT_TRUE(again.ok()) << again.error().message;
    EXPECT_EQ(again->positions, volume->positions) << name;
    EXPECT_EQ(again->tetrahedra, volume->tetrahedra) << name;
  }

  const test::CliResult check = test::runCli("check --json " + quote(dir / "tube.mesh"));
  ASSERT_EQ(check.status, 0) << check.err;
  const nlohmann::json report = nlohmann::json::parse(check.out);
  EXPECT_EQ(report.at("tets"), volume->tetCount());
  EXPECT_EQ(report.at("degenerate_tets"), 0);
  EXPECT_EQ(report.at("inverted_tets"), 0);
  EXPECT_EQ(report.at("manifold_boundary"), true);
  EXPECT_EQ(report.at("genus"), 0);
  EXPECT_EQ(report.at("unreferenced_vertices"), 0);
  std::vector<bool> onSurface(std::size_t(volume->positions.rows()), false);
  for (std::uint32_t v : volume->triangles.reshaped()) onSurface[v] = true;
  EXPECT_EQ(report.at("interior_vertices"), std::count(onSurface.begin(), onSurface.end(), false));
  if (tets) *tets = volume->tetCount();
}

TEST(CliTetrahedralize, TetgenFillsTheTubeWithinTheVolumeBound) {
  if (!onPath("tetgen")) GTEST_SKIP() << "tetgen is not installed";
  fillsTheTube("tetgen", true, 2e-4);
}

TEST(CliTetrahedralize, GmshFillsTheTubeAndKeepsItsVertexOrder) {
  if (!onPath("gmsh")) GTEST_SKIP() << "gmsh is not installed";
  // Gmsh keeps the surface's triangles, whose size sets the tetrahedra near it: the bound (as
  // an edge length) only refines the inside, so it is checked by a finer bound giving more.
  std::size_t coarse = 0, fine = 0;
  fillsTheTube("gmsh", false, 1e-3, &coarse);
  fillsTheTube("gmsh", false, 1e-5, &fine);
  EXPECT_GT(fine, 2 * coarse);
}

// A vertex on no triangle (which neither tool keeps) stays at its index, isolated; two surface
// vertices at one position, which the tools make one, are refused with both named.
TEST(CliTetrahedralize, KeepsAnIsolatedVertexAndRefusesDuplicates) {
  if (!onPath("tetgen") && !onPath("gmsh")) GTEST_SKIP() << "neither tetgen nor gmsh is installed";
  for (const std::string tool : {"tetgen", "gmsh"}) {
    if (!onPath(tool)) continue;
    SCOPED_TRACE(tool);
    test::TempDir dir;
    arap::Mesh tube = arap::makeTube(8, 8);
    const Eigen::Index n = tube.positions.rows();
    arap::Mesh isolated = tube;
    isolated.positions.conservativeResize(n + 1, 3);
    isolated.positions.row(n) = Eigen::RowVector3d(5, 5, 5);
    ASSERT_TRUE(arap::writeMesh(dir / "isolated.obj", isolated).ok());
    const test::CliResult r =
        test::runCli("tetrahedralize " + quote(dir / "isolated.obj") + " -o " +
                     quote(dir / "isolated.mesh") + " --tool " + tool);
    ASSERT_EQ(r.status, 0) << r.err;
    arap::Result<arap::Mesh> volume = arap::readMesh(dir / "isolated.mesh");
    ASSERT_TRUE(volume.ok()) << volume.error().message;
    EXPECT_EQ(volume->positions.topRows(n + 1), isolated.positions);
    EXPECT_FALSE((volume->tetrahedra.array() == std::uint32_t(n)).any());

    arap::Mesh duplicate = tube;
    duplicate.positions.conservativeResize(n + 1, 3);
    duplicate.positions.row(n) = tube.positions.row(0);
    for (Eigen::Index f = 0; f < duplicate.triangles.rows(); ++f)
      for (int c = 0; c < 3; ++c)
        if (duplicate.triangles(f, c) == 0) {
          duplicate.triangles(f, c) = std::uint32_t(n);
          f = duplicate.triangles.rows() - 1;  // one face only
          break;
        }
    ASSERT_TRUE(arap::writeMesh(dir / "duplicate.obj", duplicate).ok());
    const test::CliResult d =
        test::runCli("tetrahedralize " + quote(dir / "duplicate.obj") + " -o " +
                     quote(dir / "duplicate.mesh") + " --tool " + tool);
    EXPECT_EQ(d.status, 2);
    EXPECT_NE(d.err.find("surface vertices 0 and " + std::to_string(n) +
                         " are at the same position, and " + tool + " made them one"),
              std::string::npos)
        << d.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "duplicate.mesh"));
  }
}

TEST(CliTetrahedralize, NamesWhatToInstallWhenNoToolIsFound) {
  test::TempDir dir;
  ASSERT_TRUE(arap::writeMesh(dir / "tube.obj", arap::makeTube(4, 5)).ok());
  const test::CliResult r =
      test::runCli("tetrahedralize " + quote(dir / "tube.obj") + " -o " + quote(dir / "t.mesh"),
                   "PATH=" + (dir / "empty").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err,
            "error: neither tetgen nor gmsh is on PATH: install one (Debian: apt-get install "
            "tetgen, or apt-get install gmsh)\n");
  const test::CliResult gmsh = test::runCli(
      "tetrahedralize " + quote(dir / "tube.obj") + " -o " + quote(dir / "t.mesh") + " --tool gmsh",
      "PATH=" + (dir / "empty").string());
  EXPECT_EQ(gmsh.err, "error: gmsh is not on PATH: install it (Debian: apt-get install gmsh)\n");
  EXPECT_FALSE(std::filesystem::exists(dir / "t.mesh"));
}

TEST(CliTetrahedralize, ReportsTheToolsOutputWhenItFails) {
  test::TempDir dir;
  ASSERT_TRUE(arap::writeMesh(dir / "tube.obj", arap::makeTube(4, 5)).ok());
  test::TempDir bin;
  fakeTool(bin, "tetgen", "Error: the surface is not closed", 3);
  const test::CliResult r =
      test::runCli("tetrahedralize " + quote(dir / "tube.obj") + " -o " + quote(dir / "t.mesh"),
                   "PATH=" + bin.path().string());
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err, "error: " + (dir / "tube.obj").string() +
                       ": tetgen failed (exit status 3): Error: the surface is not closed\n");
  EXPECT_FALSE(std::filesystem::exists(dir / "t.mesh"));
}

TEST(CliTetrahedralize, RefusesAnOutputFormatBeforeRunningTheTool) {
  test::TempDir dir;
  ASSERT_TRUE(arap::writeMesh(dir / "tube.obj", arap::makeTube(4, 5)).ok());
  test::TempDir bin;
  fakeTool(bin, "tetgen", "should not run", 1);
  const test::CliResult r =
      test::runCli("tetrahedralize " + quote(dir / "tube.obj") + " -o " + quote(dir / "t.stl"),
                   "PATH=" + bin.path().string());
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err, "error: " + (dir / "t.stl").string() +
                       ": cannot write this format (expected .obj, .ply, .mesh, .node, .ele or "
                       ".msh)\n");
}

TEST(CliCheck, ReportsAVolumesTetrahedra) {
  test::TempDir dir;
  arap::Mesh bar = arap::makeTetBar(4, 1, 1);
  bar.tetrahedra.row(0).tail<2>().reverseInPlace();  // one inverted tetrahedron
  ASSERT_TRUE(arap::writeMesh(dir / "bar.msh", bar).ok());
  const test::CliResult r = test::runCli("check " + quote(dir / "bar.msh"));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("tets                    24\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("inverted tets           1\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("degenerate tets         0\n"), std::string::npos) << r.out;
}

}  // namespace
