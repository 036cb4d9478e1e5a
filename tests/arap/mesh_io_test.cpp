// Mesh reading and writing: vertex order, exact round trips, STL welding, every bad-input message.
#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "arap/mesh.hpp"
#include "arap/mesh_io.hpp"
#include "arap/test_support.hpp"

namespace {

using arap::Mesh;
using arap::readMesh;

std::vector<std::uint32_t> triangleList(const Mesh& mesh) {
  std::vector<std::uint32_t> out;
  for (Eigen::Index f = 0; f < mesh.triangles.rows(); ++f)
    for (int k = 0; k < 3; ++k) out.push_back(mesh.triangles(f, k));
  return out;
}

Mesh readOk(const std::filesystem::path& path) {
  arap::Result<Mesh> mesh = readMesh(path);
  EXPECT_TRUE(mesh.ok()) << (mesh.ok() ? "" : mesh.error().message);
  return mesh.ok() ? std::move(mesh).value() : Mesh{};
}

TEST(MeshIo, ObjKeepsTheOrderOfVLines) {
  test::TempDir dir;
  // Faces use the vertices out of order and vertex 4 is unreferenced: nothing may move.
  test::writeText(dir / "m.obj", "v 3 0 0\nv 0 1 0\nv 0 0 2\nv 7 7 7\nv 5 5 5\nf 3 1 2\nf 5 2 1\n");
  Mesh mesh = readOk(dir / "m.obj");
  ASSERT_EQ(mesh.vertexCount(), 5u);
  EXPECT_EQ(mesh.positions(0, 0), 3.0);
  EXPECT_EQ(mesh.positions(2, 2), 2.0);
  EXPECT_EQ(mesh.positions(3, 1), 7.0);
  EXPECT_EQ(mesh.positions(4, 0), 5.0);
  EXPECT_EQ(triangleList(mesh), (std::vector<std::uint32_t>{2, 0, 1, 4, 1, 0}));
}

TEST(MeshIo, ObjTriangulatesPolygonsAsFans) {
  test::TempDir dir;
  test::writeText(dir / "m.obj",
                  "v 0 0 0\nv 1 0 0\nv 2 1 0\nv 1 2 0\nv 0 1 0\n"
                  "f 1 2 3 4\nf 1 2 3 4 5\n");
  Mesh mesh = readOk(dir / "m.obj");
  EXPECT_EQ(triangleList(mesh),
            (std::vector<std::uint32_t>{0, 1, 2, 0, 2, 3, 0, 1, 2, 0, 2, 3, 0, 3, 4}));
}

TEST(MeshIo, ObjAcceptsIndexFormsAndIgnoresOtherKeywords) {
  test::TempDir dir;
  test::writeText(dir / "m.obj",
                  "# comment\r\nmtllib none.mtl\r\no thing\r\ng group\r\ns 1\r\n"
                  "v 0 0 0 1\r\nv +1 0 0 0.5 0.5 0.5\r\nv 0 1.5e0 0\r\nvt 0 0\r\nvt 1 0\r\n"
                  "vn 0 0 1\r\nvp 0.5\r\nusemtl red\r\nl 1 2\r\n"
                  "f 1/1/1 2/2/1 3//1\r\nf -3/-2 -2/-1 -1/1\r\nf 3 2 1\r\n");
  Mesh mesh = readOk(dir / "m.obj");
  ASSERT_EQ(mesh.vertexCount(), 3u);
  EXPECT_EQ(mesh.positions(1, 0), 1.0);
  EXPECT_EQ(mesh.positions(2, 1), 1.5);
  EXPECT_EQ(triangleList(mesh), (std::vector<std::uint32_t>{0, 1, 2, 0, 1, 2, 2, 1, 0}));
}

TEST(MeshIo, ObjKeepsFaceOrderAcrossGroups) {
  test::TempDir dir;
  test::writeText(dir / "m.obj",
                  "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\no a\nf 1 2 3\no b\nf 2 4 3\n"
                  "o a\nf 3 2 1\ng c\nf 4 3 2\n");
  EXPECT_EQ(triangleList(readOk(dir / "m.obj")),
            (std::vector<std::uint32_t>{0, 1, 2, 1, 3, 2, 2, 1, 0, 3, 2, 1}));
}

TEST(MeshIo, ObjAllowsFacesBeforeTheirVertices) {
  test::TempDir dir;
  test::writeText(dir / "m.obj", "f 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n");
  EXPECT_EQ(triangleList(readOk(dir / "m.obj")), (std::vector<std::uint32_t>{0, 1, 2}));
}

// Doubles of every magnitude, including the awkward ones (negative zero, subnormals, 0.1).
Mesh awkwardMesh() {
  std::mt19937_64 random(12345);
  std::vector<double> values = {0.1,
                                -0.0,
                                1.0 / 3.0,
                                5e-324,
                                2.2250738585072014e-308,
                                1e308,
                                -123456789.123456789,
                                0.30000000000000004,
                                1.0};
  while (values.size() < 3 * 40) {
    const double value = std::bit_cast<double>(random());
    if (std::isfinite(value)) values.push_back(value);
  }
  Mesh mesh;
  mesh.positions.resize(static_cast<Eigen::Index>(values.size() / 3), 3);
  for (std::size_t i = 0; i < values.size(); ++i)
    mesh.positions(static_cast<Eigen::Index>(i / 3), static_cast<Eigen::Index>(i % 3)) = values[i];
  mesh.triangles.resize(mesh.positions.rows() - 2, 3);
  for (Eigen::Index f = 0; f < mesh.triangles.rows(); ++f) {
    const auto v = static_cast<std::uint32_t>(f);
    mesh.triangles.row(f) << v, v + 2, v + 1;
  }
  return mesh;
}

void expectBitwiseEqual(const Mesh& a, const Mesh& b) {
  ASSERT_EQ(a.positions.rows(), b.positions.rows());
  for (Eigen::Index v = 0; v < a.positions.rows(); ++v)
    for (int axis = 0; axis < 3; ++axis)
      EXPECT_EQ(std::bit_cast<std::uint64_t>(a.positions(v, axis)),
                std::bit_cast<std::uint64_t>(b.positions(v, axis)))
          << "vertex " << v << " axis " << axis << ": " << a.positions(v, axis) << " vs "
          << b.positions(v, axis);
  EXPECT_EQ(triangleList(a), triangleList(b));
}

TEST(MeshIo, ObjRoundTripIsExact) {
  test::TempDir dir;
  const Mesh mesh = awkwardMesh();
  ASSERT_TRUE(arap::writeMesh(dir / "m.obj", mesh).ok());
  expectBitwiseEqual(mesh, readOk(dir / "m.obj"));
}

TEST(MeshIo, PlyRoundTripIsExact) {
  test::TempDir dir;
  const Mesh mesh = awkwardMesh();
  ASSERT_TRUE(arap::writeMesh(dir / "m.PLY", mesh).ok());
  expectBitwiseEqual(mesh, readOk(dir / "m.PLY"));
}

TEST(MeshIo, StlIsWeldedByExactPositionInFirstOccurrenceOrder) {
  test::TempDir dir;
  // Two facets sharing an edge; -0 and 0 are the same position; 1.0000001 is not 1.
  test::writeText(dir / "m.stl",
                  "solid s\n"
                  "facet normal 0 0 1\nouter loop\nvertex 2 0 0\nvertex 0 2 0\nvertex -0 0 0\n"
                  "endloop\nendfacet\n"
                  "facet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 0 2 0\nvertex 1.0000001 "
                  "-1 0\nendloop\nendfacet\n"
                  "endsolid s\n");
  Mesh mesh = readOk(dir / "m.stl");
  ASSERT_EQ(mesh.vertexCount(), 4u);
  EXPECT_EQ(mesh.positions(0, 0), 2.0);
  EXPECT_EQ(mesh.positions(1, 1), 2.0);
  EXPECT_EQ(mesh.positions(2, 0), 0.0);
  EXPECT_EQ(mesh.positions(3, 1), -1.0);
  EXPECT_EQ(triangleList(mesh), (std::vector<std::uint32_t>{0, 1, 2, 2, 1, 3}));
}

void appendBytes(std::string& out, const void* data, std::size_t size, bool bigEndian) {
  const auto* bytes = static_cast<const char*>(data);
  for (std::size_t i = 0; i < size; ++i) out += bytes[bigEndian ? size - 1 - i : i];
}
template <class T>
void appendValue(std::string& out, T value, bool bigEndian) {
  appendBytes(out, &value, sizeof value, bigEndian);
}

TEST(MeshIo, BinaryStlIsWelded) {
  test::TempDir dir;
  std::string bytes(80, ' ');
  appendValue<std::uint32_t>(bytes, 2, false);
  const float facets[2][9] = {{0, 0, 0, 1, 0, 0, 0, 1, 0}, {1, 0, 0, 1, 1, 0, 0, 1, 0}};
  for (const auto& facet : facets) {
    for (int k = 0; k < 3; ++k) appendValue<float>(bytes, 0.0f, false);  // normal
    for (float c : facet) appendValue(bytes, c, false);
    appendValue<std::uint16_t>(bytes, 0, false);
  }
  test::writeText(dir / "m.stl", bytes);
  Mesh mesh = readOk(dir / "m.stl");
  EXPECT_EQ(mesh.vertexCount(), 4u);
  EXPECT_EQ(triangleList(mesh), (std::vector<std::uint32_t>{0, 1, 2, 1, 3, 2}));
}

TEST(MeshIo, OffKeepsVertexOrderAndFans) {
  test::TempDir dir;
  test::writeText(dir / "m.off",
                  "OFF\n# a comment\n5 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n\n9 9 9.25\n"
                  "4 3 2 1 0\n3 0 1 3 255 0 0\n");
  Mesh mesh = readOk(dir / "m.off");
  ASSERT_EQ(mesh.vertexCount(), 5u);
  EXPECT_EQ(mesh.positions(4, 2), 9.25);
  EXPECT_EQ(triangleList(mesh), (std::vector<std::uint32_t>{3, 2, 1, 3, 1, 0, 0, 1, 3}));
  test::writeText(dir / "same_line.off", "OFF 3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  EXPECT_EQ(readOk(dir / "same_line.off").faceCount(), 1u);
}

TEST(MeshIo, AsciiPlyWithExtraPropertiesAndElements) {
  test::TempDir dir;
  test::writeText(dir / "m.ply",
                  "ply\nformat ascii 1.0\ncomment made by hand\nelement vertex 4\n"
                  "property float nx\nproperty double x\nproperty double y\nproperty double z\n"
                  "property uchar red\nelement face 2\nproperty uchar flags\n"
                  "property list uchar int vertex_index\nelement edge 1\nproperty int a\n"
                  "property int b\nend_header\n"
                  "9 0 0 0 255\n9 1 0 0 255\n9 1 1 0 255\n9 0.5 2 0.125 255\n"
                  "7 4 0 1 2 3\n7 3 3 2 1\n0 1\n");
  Mesh mesh = readOk(dir / "m.ply");
  ASSERT_EQ(mesh.vertexCount(), 4u);
  EXPECT_EQ(mesh.positions(3, 0), 0.5);
  EXPECT_EQ(mesh.positions(3, 2), 0.125);
  EXPECT_EQ(triangleList(mesh), (std::vector<std::uint32_t>{0, 1, 2, 0, 2, 3, 3, 2, 1}));
}

std::string binaryPly(bool bigEndian) {
  std::string out = std::string("ply\nformat ") +
                    (bigEndian ? "binary_big_endian" : "binary_little_endian") +
                    " 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                    "property double z\nproperty short extra\nelement face 1\n"
                    "property list uchar uint vertex_indices\nend_header\n";
  const double z[3] = {0.1, 0.2, 0.3};
  for (int v = 0; v < 3; ++v) {
    appendValue<float>(out, static_cast<float>(v), bigEndian);
    appendValue<float>(out, -1.5f, bigEndian);
    appendValue<double>(out, z[v], bigEndian);
    appendValue<std::int16_t>(out, -7, bigEndian);
  }
  appendValue<std::uint8_t>(out, 3, bigEndian);
  for (std::uint32_t i : {2u, 1u, 0u}) appendValue(out, i, bigEndian);
  return out;
}

TEST(MeshIo, BinaryPlyInBothByteOrders) {
  for (bool bigEndian : {false, true}) {
    test::TempDir dir;
    test::writeText(dir / "m.ply", binaryPly(bigEndian));
    Mesh mesh = readOk(dir / "m.ply");
    ASSERT_EQ(mesh.vertexCount(), 3u) << bigEndian;
    EXPECT_EQ(mesh.positions(2, 0), 2.0);
    EXPECT_EQ(mesh.positions(1, 1), -1.5);
    EXPECT_EQ(mesh.positions(2, 2), 0.3);
    EXPECT_EQ(triangleList(mesh), (std::vector<std::uint32_t>{2, 1, 0}));
  }
}

// One bad file and the exact message it must give, after "FILE".
struct BadInput {
  const char* name;
  std::string contents;
  std::string message;
};

class MeshIoBadInput : public ::testing::TestWithParam<BadInput> {};

TEST_P(MeshIoBadInput, GivesFileLineAndProblem) {
  test::TempDir dir;
  const BadInput& bad = GetParam();
  const auto path = dir / bad.name;
  test::writeText(path, bad.contents);
  arap::Result<Mesh> mesh = readMesh(path);
  ASSERT_FALSE(mesh.ok());
  EXPECT_EQ(mesh.error().message, path.string() + bad.message);
}

const std::string kTriangle = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
const std::string kPlyHead =
    "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
    "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
const std::string kPlyVertices = "0 0 0\n1 0 0\n0 1 0\n";

INSTANTIATE_TEST_SUITE_P(
    All, MeshIoBadInput,
    ::testing::Values(
        BadInput{"few.obj", "v 1 2\nf 1 2 3\n", ":1: vertex needs 3 coordinates, found 2"},
        BadInput{"word.obj", "v 0 0 0\nv 1 2 x\n", ":2: bad number 'x' in vertex"},
        BadInput{"nan.obj", "v 0 0 0\nv 1 nan 3\n", ":2: non-finite coordinate 'nan'"},
        BadInput{"huge.obj", "v 0 1e999 0\n", ":1: non-finite coordinate '1e999'"},
        BadInput{"two.obj", kTriangle + "f 1 2\n", ":4: face needs at least 3 vertices, found 2"},
        BadInput{"past.obj", kTriangle + "f 1 2 3\nf 1 2 5\n",
                 ":5: vertex index 5 out of range (3 in the file)"},
        BadInput{"back.obj", kTriangle + "f 1 2 -4\n",
                 ":4: vertex index -4 out of range (3 so far)"},
        BadInput{"zero.obj", kTriangle + "f 1 2 0\n",
                 ":4: vertex index 0 is not valid (indices start at 1)"},
        BadInput{"letter.obj", kTriangle + "f 1 2 a\n", ":4: bad face corner 'a'"},
        BadInput{"slashes.obj", kTriangle + "f 1/1/1/1 2 3\n", ":4: bad face corner '1/1/1/1'"},
        BadInput{"empty_slot.obj", kTriangle + "f 1/ 2 3\n", ":4: bad face corner '1/'"},
        BadInput{"texcoord.obj", kTriangle + "vt 0 0\nf 1/1 2/1 3/7\n",
                 ":5: texture coordinate index 7 out of range (1 in the file)"},
        BadInput{"normal.obj", kTriangle + "f 1//-1 2//1 3//1\n",
                 ":4: normal index -1 out of range (0 so far)"},
        BadInput{"nofaces.obj", kTriangle, ": no faces"}, BadInput{"empty.obj", "", ": no faces"},
        BadInput{"m.xyz", kTriangle,
                 ": unknown mesh format (expected .obj, .ply, .off, .stl, .mesh, .node, .ele or "
                 ".msh)"},
        BadInput{"notply.ply", "solid\n", ":1: not a PLY file"},
        BadInput{"format.ply", "ply\nformat binary 1.0\n", ":2: unknown PLY format 'binary'"},
        BadInput{"type.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty real x\n",
                 ":4: unknown property type 'real'"},
        BadInput{"noend.ply", "ply\nformat ascii 1.0\nelement vertex 0\n", ": no end_header line"},
        BadInput{"index.ply", kPlyHead + kPlyVertices + "3 0 1 3\n",
                 ":13: vertex index 3 out of range (3 vertices)"},
        BadInput{"negative.ply", kPlyHead + kPlyVertices + "3 0 -1 2\n",
                 ":13: vertex index -1 out of range (3 vertices)"},
        BadInput{"inf.ply", kPlyHead + "0 0 0\n1 inf 0\n0 1 0\n3 0 1 2\n",
                 ":11: non-finite coordinate"},
        // Fewer data lines than the header's rows: named before any line is read.
        BadInput{"short.ply", kPlyHead + "0 0 0\n1 0\n",
                 ": the header claims 3 'vertex' rows, but the data has only 2 lines"},
        BadInput{"long.ply", kPlyHead + kPlyVertices + "3 0 1 2 9\n", ":13: too many values"},
        BadInput{"cut.ply", kPlyHead + kPlyVertices, ": file ends inside element 'face'"},
        BadInput{"noface.ply",
                 "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                 "property float z\nend_header\n0 0 0\n",
                 ": no faces"},
        BadInput{"binary.ply",
                 "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\n"
                 "property float y\nproperty float z\nend_header\n\x01\x02",
                 ": element 'vertex' row 0: file ends early"},
        BadInput{"huge.ply",
                 "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\n"
                 "property float x\nproperty float y\nproperty float z\nend_header\n0000",
                 ": element 'vertex' row 0: file ends early"},
        BadInput{"huge.off", "OFF\n4000000000 1 0\n0 0 0\n",
                 ": file ends after 1 of 4000000000 vertices"},
        BadInput{"index.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n",
                 ":6: vertex index 7 out of range (3 vertices)"},
        BadInput{"nan.off", "OFF\n3 1 0\n0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n",
                 ":4: non-finite coordinate 'nan'"},
        BadInput{"counts.off", "OFF\nthree 1 0\n",
                 ":2: expected vertex and face counts, found 'three'"},
        BadInput{"cut.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n", ": file ends after 2 of 3 vertices"},
        BadInput{"two.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n",
                 ":6: face needs at least 3 vertices, found 2"}),
    [](const ::testing::TestParamInfo<BadInput>& param) {
      std::string name = param.param.name;
      for (char& c : name)
        if (c == '.') c = '_';
      return name;
    });

TEST(MeshIo, UnreadableFilesAreErrors) {
  test::TempDir dir;
  arap::Result<Mesh> missing = readMesh(dir / "missing.obj");
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.error().message,
            (dir / "missing.obj").string() + ": cannot open (No such file or directory)");
  std::filesystem::create_directory(dir / "folder.obj");
  arap::Result<Mesh> folder = readMesh(dir / "folder.obj");
  ASSERT_FALSE(folder.ok());
  EXPECT_EQ(folder.error().message,
            (dir / "folder.obj").string() + ": a folder, not a regular file");
  test::writeText(dir / "junk.stl", "not an stl");
  arap::Result<Mesh> junk = readMesh(dir / "junk.stl");
  ASSERT_FALSE(junk.ok());
  EXPECT_EQ(junk.error().message.rfind((dir / "junk.stl").string() + ": ", 0), 0u)
      << junk.error().message;
  EXPECT_EQ(junk.error().message.find('\n'), std::string::npos);
}

std::vector<std::string> folderEntries(const std::filesystem::path& folder) {
  std::vector<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator(folder))
    names.push_back(entry.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

TEST(MeshIo, AtomicWriteLeavesOnlyTheFile) {
  test::TempDir dir;
  test::writeText(dir / "out.obj", "old");
  ASSERT_TRUE(arap::writeFileAtomically(dir / "out.obj", "new contents").ok());
  EXPECT_EQ(test::readText(dir / "out.obj"), "new contents");
  EXPECT_EQ(folderEntries(dir.path()), std::vector<std::string>{"out.obj"});
}

TEST(MeshIo, FailedAtomicWriteLeavesNothingBehind) {
  test::TempDir dir;
  arap::Result<void> missing = arap::writeFileAtomically(dir / "no" / "out.obj", "x");
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.error().message,
            (dir / "no" / "out.obj").string() + ": cannot write (No such file or directory)");
  EXPECT_TRUE(folderEntries(dir.path()).empty());

  // The rename fails when the destination is a non-empty folder: it must survive untouched.
  std::filesystem::create_directory(dir / "taken.obj");
  test::writeText(dir / "taken.obj" / "keep", "kept");
  EXPECT_FALSE(arap::writeFileAtomically(dir / "taken.obj", "x").ok());
  EXPECT_EQ(folderEntries(dir.path()), std::vector<std::string>{"taken.obj"});
  EXPECT_EQ(test::readText(dir / "taken.obj" / "keep"), "kept");
}

TEST(MeshIo, WriteMeshRefusesWhatCannotBeReadBack) {
  test::TempDir dir;
  Mesh mesh = awkwardMesh();
  EXPECT_FALSE(arap::writeMesh(dir / "m.stl", mesh).ok());
  mesh.positions(1, 1) = std::numeric_limits<double>::quiet_NaN();
  arap::Result<void> nan = arap::writeMesh(dir / "m.obj", mesh);
  ASSERT_FALSE(nan.ok());
  EXPECT_EQ(nan.error().message,
            (dir / "m.obj").string() + ": cannot write a mesh with non-finite coordinates");
  EXPECT_TRUE(folderEntries(dir.path()).empty());
}

TEST(MeshIo, BoundingBoxDiagonal) {
  arap::Positions positions(3, 3);
  positions << 1, 2, 3, -1, 0, 3, 0, 6, 6;
  EXPECT_DOUBLE_EQ(arap::boundingBoxDiagonal(positions), std::sqrt(4.0 + 36.0 + 9.0));
  EXPECT_EQ(arap::boundingBoxDiagonal(arap::Positions(0, 3)), 0.0);
}

TEST(MeshIo, ReadsTheLargeSharedMeshQuickly) {
  ARAP_REQUIRE_SHARED();
  const auto start = std::chrono::steady_clock::now();
  Mesh mesh = readOk(test::sharedDir() / "meshes" / "igea.obj");
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(mesh.vertexCount(), 134345u);
  EXPECT_EQ(mesh.faceCount(), 268686u);
  RecordProperty("read_ms", std::to_string(static_cast<int>(seconds * 1000)));
  // A loose bound that only a pathological slowdown (say, quadratic parsing) would break.
  EXPECT_LT(seconds, 5.0);
}

}  // namespace
