// Hostile input to the readers and the scenario parser, one test per defect found by fuzzing
// (issue 10): each failed before its fix.
#include <sys/stat.h>

#include <cmath>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "arap/constraints.hpp"
#include "arap/mesh_io.hpp"
#include "arap/scenario.hpp"
#include "arap/test_support.hpp"

namespace {

using arap::Mesh;
using arap::readMeshFromMemory;

const std::string kTriangle = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";

std::string errorOf(const arap::Result<Mesh>& mesh) {
  return mesh.ok() ? std::string("(read fine)") : mesh.error().message;
}

// Defect 1: negating the most negative index overflowed (UBSan), and Release builds blamed a
// "zero value".
TEST(HostileInput, ObjMostNegativeIndexIsOutOfRange) {
  auto mesh = readMeshFromMemory("m.obj", kTriangle + "f 1 2 -9223372036854775808\n");
  EXPECT_EQ(errorOf(mesh), "m.obj:4: vertex index -9223372036854775808 out of range (3 so far)");
  mesh = readMeshFromMemory("m.obj", kTriangle + "f 1 2 9223372036854775807\n");
  EXPECT_EQ(errorOf(mesh),
            "m.obj:4: vertex index 9223372036854775807 out of range (3 in the file)");
}

std::string nested(int depth) {
  return std::string(static_cast<std::size_t>(depth), '[') +
         std::string(static_cast<std::size_t>(depth), ']');
}

// Defect 2: a deeply nested value crashed the parser's message (a recursive dump), or gave a
// 20 KB message at depth 10,000.
TEST(HostileInput, DeeplyNestedScenarioValueIsRefusedBriefly) {
  for (int depth : {100, 10'000, 100'000}) {
    auto s = arap::parseScenario(R"({"mesh":"m.obj","energy":)" + nested(depth) + "}", "s.json");
    ASSERT_FALSE(s.ok()) << depth;
    EXPECT_EQ(s.error().message, "s.json: invalid JSON: values nested deeper than 64 levels");
  }
  // Shallow containers where a name belongs are named by their kind, not dumped.
  auto s = arap::parseScenario(R"({"mesh":"m.obj","energy":[[1,2],[3]]})", "s.json");
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().message,
            "s.json: unknown energy an array (spokes, spokes_and_rims, sr_arap or elements)");
}

// Defect 13: an unknown energy or weight echoed a 100 KB value.
TEST(HostileInput, UnknownNamesAreShownShort) {
  const std::string longName(100'000, 'e');
  auto s = arap::parseScenario(R"({"mesh":"m.obj","weights":")" + longName + "\"}", "s.json");
  ASSERT_FALSE(s.ok());
  EXPECT_LT(s.error().message.size(), 160u) << s.error().message.size();
  EXPECT_NE(s.error().message.find("unknown weights \"eeee"), std::string::npos);
}

// Defect 3 and 4 in the library: a FIFO, a folder or a device is refused without being read.
TEST(HostileInput, NonRegularFilesAreRefusedWithoutReading) {
  test::TempDir dir;
  ASSERT_EQ(::mkfifo((dir / "fifo.obj").c_str(), 0600), 0);
  auto fifo = arap::readMesh(dir / "fifo.obj");  // would block forever if it opened the FIFO
  EXPECT_EQ(errorOf(fifo),
            (dir / "fifo.obj").string() + ": a named pipe (FIFO), not a regular file");
  std::filesystem::create_directory(dir / "folder.json");
  auto folder = arap::loadScenario(dir / "folder.json");
  ASSERT_FALSE(folder.ok());
  EXPECT_EQ(folder.error().message,
            (dir / "folder.json").string() + ": a folder, not a regular file");
  auto zero = arap::loadScenario("/dev/zero");
  ASSERT_FALSE(zero.ok());
  EXPECT_EQ(zero.error().message, "/dev/zero: a character device, not a regular file");
}

TEST(HostileInput, OversizedScenarioIsRefusedBeforeReading) {
  test::TempDir dir;
  const auto path = dir / "big.json";
  test::writeText(path, "{}");
  std::filesystem::resize_file(path, arap::kMaxScenarioBytes + 1);  // sparse: costs no space
  auto s = arap::loadScenario(path);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().message,
            path.string() + ": 67108865 bytes, larger than the 64 MiB read at most");
}

// Defect 3 and 13: a scenario's mesh that is a FIFO, a folder or a device is named as such.
TEST(HostileInput, ScenarioMeshThatIsNoFileIsNamed) {
  test::TempDir dir;
  ASSERT_EQ(::mkfifo((dir / "fifo.obj").c_str(), 0600), 0);
  std::filesystem::create_directory(dir / "folder.obj");
  arap::Scenario s;
  s.mesh = (dir / "fifo.obj").string();
  auto fifo = arap::resolveMeshPath(s, dir / "s.json", {});
  ASSERT_FALSE(fifo.ok());
  EXPECT_NE(fifo.error().message.find("fifo.obj is a named pipe (FIFO), not a mesh file"),
            std::string::npos)
      << fifo.error().message;
  s.mesh = "folder.obj";
  auto folder = arap::resolveMeshPath(s, dir / "s.json", {});
  ASSERT_FALSE(folder.ok());
  EXPECT_NE(folder.error().message.find("folder.obj is a folder, not a mesh file"),
            std::string::npos)
      << folder.error().message;
  s.mesh = "/dev/null";
  auto device = arap::resolveMeshPath(s, dir / "s.json", {});
  ASSERT_FALSE(device.ok());
  EXPECT_NE(device.error().message.find("/dev/null is a character device"), std::string::npos)
      << device.error().message;
}

// Defect 5: a UTF-8 byte-order mark dropped the first OBJ vertex and shifted every index.
TEST(HostileInput, ByteOrderMarkIsSkipped) {
  const std::string text = "\xEF\xBB\xBFv 5 6 7\n" + kTriangle + "f 2 3 4\nf 1 2 3\n";
  auto mesh = readMeshFromMemory("m.obj", text);
  ASSERT_TRUE(mesh.ok()) << errorOf(mesh);
  EXPECT_EQ(mesh->vertexCount(), 4u);
  EXPECT_EQ(mesh->positions(0, 0), 5.0);
  EXPECT_EQ(mesh->triangles(1, 0), 0u);
  auto off = readMeshFromMemory("m.off", "\xEF\xBB\xBFOFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  EXPECT_TRUE(off.ok()) << errorOf(off);
}

// Defect 9: an axis whose norm overflows collapsed the handle onto its pivot; a tiny one was
// refused as zero.
TEST(HostileInput, RotationAxisOfAnyScaleKeepsItsDirection) {
  arap::RigidTransform unit;
  unit.axis = {1, 1, 1};
  unit.degrees = 90;
  const Eigen::Vector3d p(1, 0, 0);
  for (double scale : {1e200, 1e-170, 1e308, 5e-324}) {
    arap::RigidTransform t = unit;
    t.axis *= scale;
    EXPECT_LT((t.apply(p) - unit.apply(p)).norm(), 1e-15) << scale;
  }
  auto s = arap::parseScenario(
      R"({"mesh":"m.obj","handles":[{"vertices":[1],"rotate":{"axis":[1e-170,0,0],"degrees":90}}]})",
      "s.json");
  ASSERT_TRUE(s.ok()) << s.error().message;
  EXPECT_TRUE(s->constraints.validate(3).ok());
  const Eigen::Vector3d turned = s->constraints.handles[0].transform.apply({0, 1, 0});
  EXPECT_LT((turned - Eigen::Vector3d(0, 0, 1)).norm(), 1e-15);
}

// Defect 10: finite input with non-finite targets passed; now the field at fault is named.
TEST(HostileInput, TargetsOutOfDoubleRangeNameTheirField) {
  arap::Constraints c;
  c.fixed = {0};
  c.handles.push_back({{1}, {}});
  c.handles[0].transform.translate = {1e200, 0, 0};
  auto r = c.validate(3);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message, "handles[0].translate is too large (a component beyond 1e100)");
  c.handles[0].transform.translate = {0, 0, 0};
  c.handles[0].transform.pivot = {1e308, 0, 0};
  r = c.validate(3);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message, "handles[0].rotate.pivot is too large (a component beyond 1e100)");

  // A huge angle is a rotation like any other, taken modulo whole turns.
  c.handles[0].transform.pivot = {0, 0, 0};
  c.handles[0].transform.degrees = 1e308;
  EXPECT_TRUE(c.validate(3).ok());
  EXPECT_TRUE(c.handles[0].transform.rotation().allFinite());

  // A mesh far out makes targets far out even with a modest transform.
  arap::Positions rest(3, 3);
  rest << 0, 0, 0, 1e300, 0, 0, 0, 1, 0;
  c.handles[0].transform.degrees = 0;
  c.handles[0].transform.translate = {1, 0, 0};
  auto targets = c.validateTargets(rest);
  ASSERT_FALSE(targets.ok());
  EXPECT_EQ(targets.error().message,
            "handles[0] puts vertex 1 at a target too far out (beyond 1e100)");
  rest(1, 0) = 1;
  EXPECT_TRUE(c.validateTargets(rest).ok());
}

// Defect 13: \v and \f in a face line made the two OBJ passes disagree ("could not be read
// consistently", no line). Both now split there.
TEST(HostileInput, ObjVerticalTabAndFormFeedSeparateTokens) {
  auto mesh = readMeshFromMemory("m.obj", "v 0 0 0\nv 1\v0 0\nv 0 1 0\nf 1\v2\f3\n");
  ASSERT_TRUE(mesh.ok()) << errorOf(mesh);
  EXPECT_EQ(mesh->faceCount(), 1u);
  EXPECT_EQ(mesh->triangles(0, 2), 2u);
}

// Defect 13: STL errors passed assimp's internal wording through.
TEST(HostileInput, StlMessagesSpeakOfTheFile) {
  EXPECT_EQ(errorOf(readMeshFromMemory("m.stl", "")), "m.stl: empty file");
  const std::string junk = errorOf(readMeshFromMemory("m.stl", "solid x\nfacet nonsense\n"));
  EXPECT_EQ(junk.rfind("m.stl: ", 0), 0u) << junk;
  EXPECT_EQ(junk.find("$$$"), std::string::npos) << junk;
  EXPECT_EQ(junk.find("ReadFileFromMemory"), std::string::npos) << junk;
  EXPECT_EQ(errorOf(readMeshFromMemory("m.stl", "x")).find("ReadFileFromMemory"),
            std::string::npos);
}

// Defect 13: a PLY with many properties said "lacks x, y or z"; a huge claimed count said
// "too many values" on the first face line.
TEST(HostileInput, PlyHeaderClaimsAreNamed) {
  std::string many = "ply\nformat ascii 1.0\nelement vertex 1\n";
  for (int p = 0; p < 65; ++p) many += "property float p" + std::to_string(p) + "\n";
  many += "property float x\nproperty float y\nproperty float z\nend_header\n";
  EXPECT_EQ(errorOf(readMeshFromMemory("m.ply", many)),
            "m.ply:68: element 'vertex' has more than 64 properties, the most supported");
  const std::string huge =
      "ply\nformat ascii 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  EXPECT_EQ(errorOf(readMeshFromMemory("m.ply", huge)),
            "m.ply: the header claims 4000000000 'vertex' rows, but the data has only 4 lines");
}

}  // namespace
