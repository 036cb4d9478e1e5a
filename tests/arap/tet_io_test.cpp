// Volume meshes: the tetrahedral bar, boundary surfaces, the Medit / TetGen / Gmsh readers and
// writers (exact round trips, every bad-input message we promise) and `check` on a volume.
#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "arap/generate.hpp"
#include "arap/mesh.hpp"
#include "arap/mesh_check.hpp"
#include "arap/mesh_io.hpp"
#include "arap/test_support.hpp"
#include "arap/volume.hpp"

namespace {

using arap::Mesh;

Mesh readOk(const std::filesystem::path& path) {
  arap::Result<Mesh> mesh = arap::readMesh(path);
  EXPECT_TRUE(mesh.ok()) << (mesh.ok() ? "" : mesh.error().message);
  return mesh.ok() ? std::move(mesh).value() : Mesh{};
}

std::string readError(const std::filesystem::path& path) {
  arap::Result<Mesh> mesh = arap::readMesh(path);
  EXPECT_FALSE(mesh.ok()) << path;
  return mesh.ok() ? "" : mesh.error().message;
}

// The volume a closed triangle surface encloses (divergence theorem): positive when every face
// points outward.
double enclosedVolume(const Mesh& mesh) {
  double sum = 0;
  for (Eigen::Index f = 0; f < mesh.triangles.rows(); ++f) {
    const Eigen::Vector3d a = mesh.positions.row(mesh.triangles(f, 0)).transpose();
    const Eigen::Vector3d b = mesh.positions.row(mesh.triangles(f, 1)).transpose();
    const Eigen::Vector3d c = mesh.positions.row(mesh.triangles(f, 2)).transpose();
    sum += a.dot(b.cross(c));
  }
  return sum / 6;
}

double tetVolume(const Mesh& mesh) {
  double sum = 0;
  for (Eigen::Index t = 0; t < mesh.tetrahedra.rows(); ++t)
    sum += arap::sixSignedVolume(mesh.positions, mesh.tetrahedra, t) / 6;
  return sum;
}

// The bar with every coordinate moved by an irregular amount, so that its digits are long.
Mesh jitteredBar() {
  Mesh bar = arap::makeTetBar(6, 2, 3);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> jitter(-0.01, 0.01);
  for (Eigen::Index i = 0; i < bar.positions.size(); ++i) bar.positions.data()[i] += jitter(rng);
  return arap::makeVolumeMesh(bar.positions, bar.tetrahedra);
}

TEST(TetBar, CountsOrientationAndClosedOutwardBoundary) {
  const int nx = 5, ny = 2, nz = 3;
  const Mesh bar = arap::makeTetBar(nx, ny, nz);
  EXPECT_EQ(bar.vertexCount(), std::size_t((nx + 1) * (ny + 1) * (nz + 1)));
  ASSERT_EQ(bar.tetCount(), std::size_t(6 * nx * ny * nz));
  for (Eigen::Index t = 0; t < bar.tetrahedra.rows(); ++t)
    EXPECT_GT(arap::sixSignedVolume(bar.positions, bar.tetrahedra, t), 0) << "tet " << t;
  EXPECT_NEAR(tetVolume(bar), 2.0 * 0.25 * 0.25, 1e-12);
  // Each boundary cell face is two triangles; the faces meet exactly (a closed surface).
  EXPECT_EQ(bar.faceCount(), std::size_t(4 * (nx * ny + ny * nz + nx * nz)));
  EXPECT_NEAR(enclosedVolume(bar), 2.0 * 0.25 * 0.25, 1e-12);
  const arap::MeshReport report = arap::checkMesh(bar);
  EXPECT_EQ(report.boundaryEdges, 0u);
  EXPECT_EQ(report.sameDirectionEdges, 0u);
  EXPECT_EQ(report.genus, std::optional<std::size_t>(0));
  EXPECT_EQ(report.tets, bar.tetCount());
  EXPECT_EQ(report.invertedTets, 0u);
  EXPECT_EQ(report.degenerateTets, 0u);
  EXPECT_EQ(report.boundaryFaces, bar.faceCount());
  EXPECT_EQ(report.nonManifoldFaces, 0u);
  EXPECT_TRUE(report.manifoldBoundary());
}

TEST(TetBoundary, FacesOutwardWhicheverWayTheTetsAreOriented) {
  Mesh bar = arap::makeTetBar(3, 1, 1);
  // Reverse every tetrahedron: the boundary must still face out, and come out in the same order
  // of tetrahedra.
  Mesh flipped = bar;
  flipped.tetrahedra.col(2).swap(flipped.tetrahedra.col(3));
  flipped = arap::makeVolumeMesh(flipped.positions, flipped.tetrahedra);
  EXPECT_NEAR(tetVolume(flipped), -tetVolume(bar), 1e-12);
  EXPECT_NEAR(enclosedVolume(flipped), enclosedVolume(bar), 1e-12);
  EXPECT_GT(enclosedVolume(flipped), 0);
  EXPECT_EQ(flipped.faceCount(), bar.faceCount());
}

TEST(TetBoundary, TwoTetsShareTheirCommonFace) {
  Mesh m;
  m.positions.resize(5, 3);
  m.positions << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, -1;
  m.tetrahedra.resize(2, 4);
  m.tetrahedra << 0, 1, 2, 3, 0, 2, 1, 4;
  m.triangles = arap::boundarySurface(m.positions, m.tetrahedra);
  EXPECT_EQ(m.faceCount(), 6u);  // 8 faces, the shared one left out
  EXPECT_NEAR(enclosedVolume(m), 2.0 / 6, 1e-15);
  for (Eigen::Index f = 0; f < m.triangles.rows(); ++f) {
    const auto row = m.triangles.row(f);
    const bool shared = (row.array() != 3).all() && (row.array() != 4).all();
    EXPECT_FALSE(shared) << "face " << f;
  }
}

TEST(TetIo, RoundTripsExactlyThroughEveryVolumeFormat) {
  test::TempDir dir;
  const Mesh bar = jitteredBar();
  for (const char* name : {"bar.mesh", "bar.node", "bar.ele", "bar.msh"}) {
    SCOPED_TRACE(name);
    ASSERT_TRUE(arap::writeMesh(dir / name, bar).ok());
    const Mesh again = readOk(dir / name);
    EXPECT_EQ(again.positions, bar.positions);
    EXPECT_EQ(again.tetrahedra, bar.tetrahedra);
    EXPECT_EQ(again.triangles, bar.triangles);
  }
}

TEST(TetIo, TetGenWritesBothFilesOrNeither) {
  test::TempDir dir;
  const Mesh bar = arap::makeTetBar(2, 1, 1);
  ASSERT_TRUE(arap::writeMesh(dir / "a.ele", bar).ok());
  EXPECT_TRUE(std::filesystem::exists(dir / "a.node"));
  EXPECT_TRUE(std::filesystem::exists(dir / "a.ele"));
  // A folder where the .ele would go: the .node must not be written either.
  std::filesystem::create_directory(dir / "b.ele");
  EXPECT_FALSE(arap::writeMesh(dir / "b.node", bar).ok());
  EXPECT_FALSE(std::filesystem::exists(dir / "b.node"));
}

TEST(TetIo, VolumeToSurfaceFormatsWritesTheBoundaryWithAllVertices) {
  test::TempDir dir;
  Mesh bar = arap::makeTetBar(2, 1, 1);
  for (const char* name : {"bar.obj", "bar.ply"}) {
    ASSERT_TRUE(arap::writeMesh(dir / name, bar).ok());
    const Mesh surface = readOk(dir / name);
    EXPECT_FALSE(surface.isVolume());
    EXPECT_EQ(surface.positions, bar.positions);
    EXPECT_EQ(surface.triangles, bar.triangles);
  }
}

TEST(TetIo, SurfacesInVolumeFormats) {
  test::TempDir dir;
  Mesh surface = arap::makeTube(4, 5);
  for (const char* name : {"tube.mesh", "tube.msh"}) {
    ASSERT_TRUE(arap::writeMesh(dir / name, surface).ok()) << name;
    const Mesh again = readOk(dir / name);
    EXPECT_FALSE(again.isVolume());
    EXPECT_EQ(again.positions, surface.positions);
    EXPECT_EQ(again.triangles, surface.triangles);
  }
  arap::Result<void> tetgen = arap::writeMesh(dir / "tube.node", surface);
  ASSERT_FALSE(tetgen.ok());
  EXPECT_EQ(tetgen.error().message, (dir / "tube.node").string() +
                                        ": TetGen files hold tetrahedra, and this mesh has none");
  EXPECT_FALSE(arap::formatMesh("x.ele", arap::makeTetBar(1, 1, 1)).ok());
}

TEST(TetIo, MeditSkipsCommentsReferencesAndOtherSections) {
  test::TempDir dir;
  test::writeText(dir / "m.mesh",
                  "# a comment\nMeshVersionFormatted 1\n\nDimension\n3\nVertices\n5\n"
                  "0 0 0 1\n1 0 0 1\n0 1 0 1\n0 0 1 1\n1 1 1 2 # fifth\n"
                  "Edges 1\n1 2 0\nCorners 2 1 2\nTriangles\n1\n1 2 3 7\n"
                  "Tetrahedra\n2\n1 2 3 4 0\n2 3 4 5 0\nEnd\n");
  const Mesh m = readOk(dir / "m.mesh");
  ASSERT_EQ(m.vertexCount(), 5u);
  EXPECT_EQ(m.positions(4, 2), 1.0);
  ASSERT_EQ(m.tetCount(), 2u);
  EXPECT_EQ(m.tetrahedra(1, 3), 4u);
  EXPECT_EQ(m.faceCount(), 6u);  // the file's triangle is replaced by the boundary
}

TEST(TetIo, MeditTwoDimensionalVerticesLieInZZero) {
  test::TempDir dir;
  test::writeText(dir / "m.mesh",
                  "MeshVersionFormatted 2\nDimension 2\nVertices 3\n0 0 1\n2 0 1\n0 3 1\n"
                  "Triangles 1\n1 2 3 0\nEnd\n");
  const Mesh m = readOk(dir / "m.mesh");
  EXPECT_EQ(m.positions(2, 1), 3.0);
  EXPECT_EQ(m.positions.col(2).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(m.faceCount(), 1u);
}

TEST(TetIo, TetGenNumberedFromOneWithAttributesAndMarkers) {
  test::TempDir dir;
  test::writeText(dir / "t.node",
                  "# points\n5 3 1 1\n1 0 0 0 9.5 1\n2 1 0 0 9.5 1\n3 0 1 0 9.5 0\n"
                  "4 0 0 1 9.5 1\n5 0 0 -1 9.5 1\n");
  test::writeText(dir / "t.ele", "2 4 1\n1 1 2 3 4 7\n2 1 3 2 5 7 # second\n");
  for (const char* name : {"t.node", "t.ele"}) {
    const Mesh m = readOk(dir / name);
    ASSERT_EQ(m.tetCount(), 2u) << name;
    EXPECT_EQ(m.tetrahedra(0, 0), 0u);
    EXPECT_EQ(m.tetrahedra(1, 3), 4u);
    EXPECT_EQ(m.positions(4, 2), -1.0);
    EXPECT_EQ(m.faceCount(), 6u);
  }
}

TEST(TetIo, Gmsh22MapsTagsInOrderAndSkipsOtherElements) {
  test::TempDir dir;
  test::writeText(dir / "m.msh",
                  "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$PhysicalNames\n1\n3 1 \"v\"\n"
                  "$EndPhysicalNames\n$Nodes\n5\n10 0 0 0\n7 1 0 0\n30 0 1 0\n4 0 0 1\n"
                  "5 1 1 1\n$EndNodes\n$Elements\n4\n1 15 2 0 1 10\n2 1 2 0 1 10 7\n"
                  "3 4 2 1 1 10 7 30 4\n4 2 2 0 1 10 7 30\n$EndElements\n");
  const Mesh m = readOk(dir / "m.msh");
  ASSERT_EQ(m.vertexCount(), 5u);
  EXPECT_EQ(m.positions(1, 0), 1.0);  // tag 7, second in the file
  ASSERT_EQ(m.tetCount(), 1u);
  EXPECT_EQ(m.tetrahedra.row(0), (Eigen::RowVector4<std::uint32_t>(0, 1, 2, 3)));
  EXPECT_EQ(m.faceCount(), 4u);  // the boundary, not the file's one triangle
}

TEST(TetIo, Gmsh41ReadsBlocksEntitiesAndParametricNodes) {
  test::TempDir dir;
  test::writeText(dir / "m.msh",
                  "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Entities\n0 0 0 1\n"
                  "1 0 0 0 1 1 1 0 0\n$EndEntities\n$Nodes\n2 4 1 9\n"
                  "2 1 1 2\n9\n3\n0 0 0 0.5 0.5\n1 0 0 0.5 0.5\n"
                  "3 1 0 2\n1\n2\n0 1 0\n0 0 1\n$EndNodes\n"
                  "$Elements\n2 2 1 2\n1 1 1 1\n1 9 3\n3 1 4 1\n2 9 3 1 2\n$EndElements\n");
  const Mesh m = readOk(dir / "m.msh");
  ASSERT_EQ(m.vertexCount(), 4u);
  EXPECT_EQ(m.positions(1, 0), 1.0);
  EXPECT_EQ(m.positions(3, 2), 1.0);
  ASSERT_EQ(m.tetCount(), 1u);
  EXPECT_EQ(m.tetrahedra.row(0), (Eigen::RowVector4<std::uint32_t>(0, 1, 2, 3)));
}

struct BadVolume {
  const char* name;
  std::string text;
  std::string message;  // after the file name
};

class TetIoBadInput : public ::testing::TestWithParam<BadVolume> {};

TEST_P(TetIoBadInput, NamesFileLineAndProblem) {
  test::TempDir dir;
  const BadVolume& c = GetParam();
  test::writeText(dir / c.name, c.text);
  // A TetGen file's companion, well formed, beside it.
  const std::filesystem::path path = dir / c.name;
  if (path.extension() == ".ele")
    test::writeText(std::filesystem::path(path).replace_extension(".node"),
                    "4 3 0 0\n0 0 0 0\n1 1 0 0\n2 0 1 0\n3 0 0 1\n");
  if (path.extension() == ".node")
    test::writeText(std::filesystem::path(path).replace_extension(".ele"), "1 4 0\n0 0 1 2 3\n");
  EXPECT_EQ(readError(dir / c.name), (dir / c.name).string() + c.message);
}

const std::string kMeditHead =
    "MeshVersionFormatted 2\nDimension 3\nVertices 4\n"
    "0 0 0 0\n1 0 0 0\n0 1 0 0\n0 0 1 0\n";
const std::string kGmshHead = "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n";
const std::string kGmshNodes = "$Nodes\n4\n1 0 0 0\n2 1 0 0\n3 0 1 0\n4 0 0 1\n$EndNodes\n";

INSTANTIATE_TEST_SUITE_P(
    Messages, TetIoBadInput,
    ::testing::Values(
        BadVolume{"binary.mesh", "\x01\x00\x00\x00",
                  ":1: expected MeshVersionFormatted, found "
                  "'\x01' (only ASCII .mesh is read; binary "
                  "is .meshb)"},
        BadVolume{"index.mesh", kMeditHead + "Tetrahedra 1\n1 2 3 5 0\nEnd\n",
                  ":9: vertex index 5 out of range (4 vertices, numbered from 1)"},
        BadVolume{"nan.mesh", "MeshVersionFormatted 2\nDimension 3\nVertices 1\n0 nan 0 0\n",
                  ":4: non-finite coordinate 'nan'"},
        BadVolume{"short.mesh", kMeditHead + "Tetrahedra 2\n1 2 3 4 0\n",
                  ": file ends after 1 of 2 tetrahedra"},
        BadVolume{"count.mesh", kMeditHead + "Tetrahedra 2\n1 2 3 4 0\nEnd\n",
                  ":10: bad index 'End' in entry 2 of 2 tetrahedra"},
        BadVolume{"order.mesh", "MeshVersionFormatted 2\nTetrahedra 1\n1 2 3 4 0\n",
                  ":2: a tetrahedra section before Vertices"},
        BadVolume{"keyword.mesh", kMeditHead + "Bricks 1\n", ":8: unknown keyword 'Bricks'"},
        BadVolume{"dimension.mesh", "MeshVersionFormatted 2\nDimension 4\n",
                  ":2: Dimension 4 (expected 2 or 3)"},
        BadVolume{"index.ele", "1 4 0\n0 0 1 2 4\n",
                  ":2: point index 4 out of range (4 points, numbered from 0)"},
        BadVolume{"short.ele", "2 4 0\n0 0 1 2 3\n", ": file ends after 1 of 2 tetrahedra"},
        BadVolume{"nodes.ele", "1 6 0\n0 0 1 2 3 0 0\n",
                  ":1: 6 nodes per tetrahedron (expected 4 or 10)"},
        BadVolume{"missing.ele", "1 4 0\n0 0 1 2\n", ":2: missing corner index"},
        BadVolume{"gap.node", "3 3 0 0\n1 0 0 0\n2 1 0 0\n4 0 1 0\n",
                  ":4: point number 4, expected 3 (numbers run consecutively)"},
        BadVolume{"inf.node", "1 3 0 0\n0 0 inf 0\n", ":2: non-finite coordinate 'inf'"},
        BadVolume{"nan.msh", kGmshHead + "$Nodes\n1\n1 0 -nan 0\n$EndNodes\n",
                  ":6: non-finite coordinate '-nan'"},
        BadVolume{"version.msh", "$MeshFormat\n3.0 0 8\n$EndMeshFormat\n",
                  ":2: Gmsh format '3.0' is not read (2.2 or 4.1 are)"},
        BadVolume{"binary.msh", "$MeshFormat\n4.1 1 8\n$EndMeshFormat\n",
                  ":2: binary .msh is not read (save it as ASCII)"},
        BadVolume{"tag.msh", kGmshHead + kGmshNodes + "$Elements\n1\n1 4 0 1 2 3 9\n$EndElements\n",
                  ":13: element names node 9, which $Nodes does not list"},
        BadVolume{"count.msh", kGmshHead + "$Nodes\n2\n1 0 0 0\n$EndNodes\n",
                  ":7: '$EndNodes' inside the $Nodes section (it holds fewer entries than its "
                  "counts say)"},
        BadVolume{"more.msh", kGmshHead + "$Nodes\n1\n1 0 0 0\n2 1 0 0\n$EndNodes\n",
                  ":7: expected $EndNodes, found '2' (the section holds more than its count "
                  "says)"},
        BadVolume{"end.msh", kGmshHead + kGmshNodes + "$Elements\n0\n",
                  ": file ends before $EndElements"},
        BadVolume{"unclosed.msh", kGmshHead + "$Comments\nhello\n",
                  ":4: section '$Comments' has no '$EndComments'"},
        BadVolume{"noface.msh", kGmshHead + kGmshNodes, ": no faces"},
        BadVolume{"blocks.msh",
                  "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n1 3 1 3\n3 1 0 2\n1\n2\n"
                  "0 0 0\n1 0 0\n$EndNodes\n",
                  ":10: the $Nodes header says 3 nodes, its blocks hold 2"}),
    [](const ::testing::TestParamInfo<BadVolume>& param) {
      std::string name = param.param.name;
      for (char& ch : name)
        if (ch == '.') ch = '_';
      return name;
    });

TEST(TetIo, TetGenNeedsItsCompanion) {
  test::TempDir dir;
  test::writeText(dir / "lone.node", "4 3 0 0\n0 0 0 0\n1 1 0 0\n2 0 1 0\n3 0 0 1\n");
  EXPECT_EQ(readError(dir / "lone.node"),
            (dir / "lone.ele").string() + ": cannot open (No such file or directory)");
  arap::Result<Mesh> memory = arap::readMeshFromMemory("x.node", "4 3 0 0\n");
  ASSERT_FALSE(memory.ok());
  EXPECT_NE(memory.error().message.find("two files"), std::string::npos);
}

TEST(TetCheck, CountsInvertedDegenerateAndNonManifoldTets) {
  Mesh m;
  m.positions.resize(7, 3);
  m.positions << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1,  // a corner tet
      0, 0, -1,                                       // below the base
      1, 1, 0,                                        // in the base's plane
      -1, -1, 0.5;
  m.tetrahedra.resize(4, 4);
  m.tetrahedra << 0, 1, 2, 3,  // positive
      0, 1, 2, 4,              // shares face 012, and is inverted
      0, 1, 2, 5,              // flat: a third tet on face 012
      0, 1, 3, 6;
  m.triangles = arap::boundarySurface(m.positions, m.tetrahedra);
  const arap::MeshReport r = arap::checkMesh(m);
  EXPECT_EQ(r.tets, 4u);
  EXPECT_EQ(r.invertedTets, 1u);
  EXPECT_EQ(r.degenerateTets, 1u);
  EXPECT_EQ(r.nonManifoldFaces, 1u);
  EXPECT_EQ(r.boundaryFaces, m.faceCount());
  EXPECT_NE(arap::toText(r).find("inverted tets           1\n"), std::string::npos);
  EXPECT_NE(arap::toJson(r).find("\"degenerate_tets\": 1"), std::string::npos);
  // A surface's report says nothing about tetrahedra.
  EXPECT_EQ(arap::toJson(arap::checkMesh(arap::makeTube(4, 5))).find("tets"), std::string::npos);
}

}  // namespace
