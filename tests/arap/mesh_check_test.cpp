// The mesh report: small meshes built to have one property each, and the shared meshes against
// the table in shared/meshes/SOURCES.md.
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "arap/mesh_check.hpp"
#include "arap/mesh_io.hpp"
#include "arap/test_support.hpp"

namespace {

using arap::checkMesh;
using arap::Mesh;
using arap::MeshReport;

Mesh makeMesh(const std::vector<double>& xyz, const std::vector<std::uint32_t>& faces) {
  Mesh mesh;
  mesh.positions.resize(static_cast<Eigen::Index>(xyz.size() / 3), 3);
  for (std::size_t i = 0; i < xyz.size(); ++i)
    mesh.positions(static_cast<Eigen::Index>(i / 3), static_cast<Eigen::Index>(i % 3)) = xyz[i];
  mesh.triangles.resize(static_cast<Eigen::Index>(faces.size() / 3), 3);
  for (std::size_t i = 0; i < faces.size(); ++i)
    mesh.triangles(static_cast<Eigen::Index>(i / 3), static_cast<Eigen::Index>(i % 3)) = faces[i];
  return mesh;
}

const std::vector<double> kTetrahedron = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};

TEST(MeshCheck, ClosedTetrahedron) {
  const MeshReport r = checkMesh(makeMesh(kTetrahedron, {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3}));
  EXPECT_EQ(r.vertices, 4u);
  EXPECT_EQ(r.faces, 4u);
  EXPECT_EQ(r.edges, 6u);
  EXPECT_EQ(r.components, 1u);
  EXPECT_EQ(r.boundaryLoops, 0u);
  EXPECT_EQ(r.boundaryEdges, 0u);
  EXPECT_EQ(r.nonManifoldEdges, 0u);
  EXPECT_EQ(r.nonManifoldVertices, 0u);
  EXPECT_EQ(r.sameDirectionEdges, 0u);
  EXPECT_EQ(r.genus, std::optional<std::size_t>(0));
  // The corner tetrahedron has only right and acute angles: every weight is positive or zero.
  EXPECT_EQ(r.negativeCotanEdges, 0u);
  EXPECT_EQ(r.obtuseTriangles, 0u);
}

TEST(MeshCheck, ObtuseTriangleHasOneNegativeBoundaryWeight) {
  // 120 degrees at vertex 0: cot is negative and, on a boundary edge, the only term.
  const double s = std::sqrt(3.0) / 2;
  const MeshReport r = checkMesh(makeMesh({0, 0, 0, 1, 0, 0, -0.5, s, 0}, {0, 1, 2}));
  EXPECT_EQ(r.boundaryEdges, 3u);
  EXPECT_EQ(r.boundaryLoops, 1u);
  EXPECT_EQ(r.negativeCotanEdges, 1u);
  EXPECT_EQ(r.obtuseTriangles, 1u);
}

TEST(MeshCheck, InteriorEdgeSumsBothCotangents) {
  // Two triangles on edge 0-1: 100 degrees on one side, 60 on the other. cot 100 + cot 60 > 0.
  const double a = 100.0 * M_PI / 180.0;
  const double h = 0.5 / std::tan(a / 2);
  const MeshReport r = checkMesh(
      makeMesh({0, 0, 0, 1, 0, 0, 0.5, h, 0, 0.5, -std::sqrt(3.0) / 2, 0}, {0, 1, 2, 1, 0, 3}));
  EXPECT_EQ(r.edges, 5u);
  EXPECT_EQ(r.boundaryLoops, 1u);
  EXPECT_EQ(r.obtuseTriangles, 1u);
  EXPECT_EQ(r.negativeCotanEdges, 0u);
}

TEST(MeshCheck, BowtieVertexIsNonManifold) {
  // Two triangles meeting only at vertex 0: two fans, and two boundary loops through vertex 0.
  const MeshReport r =
      checkMesh(makeMesh({0, 0, 0, 1, 0, 0, 1, 1, 0, -1, 0, 0, -1, -1, 0}, {0, 1, 2, 0, 3, 4}));
  EXPECT_EQ(r.components, 1u);
  EXPECT_EQ(r.nonManifoldVertices, 1u);
  EXPECT_EQ(r.nonManifoldEdges, 0u);
  EXPECT_EQ(r.boundaryLoops, 2u);
  EXPECT_FALSE(r.genus.has_value());
}

TEST(MeshCheck, EdgeWithThreeFacesIsNonManifold) {
  const MeshReport r = checkMesh(
      makeMesh({0, 0, 0, 1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1}, {0, 1, 2, 1, 0, 3, 0, 1, 4}));
  EXPECT_EQ(r.edges, 7u);
  EXPECT_EQ(r.nonManifoldEdges, 1u);
  EXPECT_EQ(r.boundaryEdges, 6u);
  // Faces 0 and 2 both run 0 -> 1.
  EXPECT_EQ(r.sameDirectionEdges, 1u);
  EXPECT_FALSE(r.genus.has_value());
}

TEST(MeshCheck, FlippedFaceRunsAnEdgeInTheSameDirection) {
  const MeshReport r =
      checkMesh(makeMesh({0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0}, {0, 1, 2, 1, 2, 3}));
  EXPECT_EQ(r.sameDirectionEdges, 1u);
  EXPECT_EQ(r.nonManifoldVertices, 0u);
  EXPECT_FALSE(r.genus.has_value());
}

TEST(MeshCheck, DegenerateDuplicateAndUnreferenced) {
  // Face 1 repeats an index, face 2 is collinear, face 3 repeats face 0, vertex 5 is unused.
  const MeshReport r = checkMesh(makeMesh({0, 0, 0, 1, 0, 0, 0, 1, 0, 2, 0, 0, 3, 0, 0, 9, 9, 9},
                                          {0, 1, 2, 0, 0, 1, 1, 3, 4, 2, 0, 1}));
  EXPECT_EQ(r.degenerateFaces, 2u);
  EXPECT_EQ(r.duplicateFaces, 1u);
  EXPECT_EQ(r.unreferencedVertices, 1u);
  EXPECT_EQ(r.components, 1u);
}

TEST(MeshCheck, ComponentsIgnoreIsolatedVertices) {
  std::vector<double> xyz = kTetrahedron;
  for (double c : kTetrahedron) xyz.push_back(c + 5);
  xyz.insert(xyz.end(), {7, 7, 7});
  const MeshReport r = checkMesh(
      makeMesh(xyz, {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3, 4, 6, 5, 4, 5, 7, 4, 7, 6, 5, 6, 7}));
  EXPECT_EQ(r.components, 2u);
  EXPECT_EQ(r.unreferencedVertices, 1u);
  EXPECT_EQ(r.genus, std::optional<std::size_t>(0));
}

TEST(MeshCheck, JsonAndTextNameEveryField) {
  const MeshReport r = checkMesh(makeMesh({0, 0, 0, 1, 0, 0, 0, 1, 0}, {0, 1, 2}));
  const nlohmann::json json = nlohmann::json::parse(arap::toJson(r));
  EXPECT_EQ(json.at("vertices"), 3);
  EXPECT_EQ(json.at("faces"), 1);
  EXPECT_EQ(json.at("edges"), 3);
  EXPECT_EQ(json.at("components"), 1);
  EXPECT_EQ(json.at("boundary_loops"), 1);
  EXPECT_EQ(json.at("boundary_edges"), 3);
  EXPECT_EQ(json.at("non_manifold_edges"), 0);
  EXPECT_EQ(json.at("non_manifold_vertices"), 0);
  EXPECT_EQ(json.at("degenerate_faces"), 0);
  EXPECT_EQ(json.at("duplicate_faces"), 0);
  EXPECT_EQ(json.at("unreferenced_vertices"), 0);
  EXPECT_EQ(json.at("same_direction_edges"), 0);
  EXPECT_EQ(json.at("negative_cotan_edges"), 0);
  EXPECT_EQ(json.at("obtuse_triangles"), 0);
  EXPECT_EQ(json.at("genus"), 0);
  EXPECT_EQ(json.size(), 15u);

  const MeshReport bowtie =
      checkMesh(makeMesh({0, 0, 0, 1, 0, 0, 1, 1, 0, -1, 0, 0, -1, -1, 0}, {0, 1, 2, 0, 3, 4}));
  EXPECT_TRUE(nlohmann::json::parse(arap::toJson(bowtie)).at("genus").is_null());
  const std::string text = arap::toText(bowtie);
  EXPECT_NE(text.find("non-manifold vertices   1\n"), std::string::npos) << text;
  EXPECT_NE(text.find("genus                   n/a"), std::string::npos) << text;
}

// One row of the table in shared/meshes/SOURCES.md.
struct TableRow {
  const char* mesh;
  std::size_t vertices, faces, components, boundaryLoops, nonManifoldEdges, nonManifoldVertices;
  std::optional<std::size_t> genus;
  std::size_t edges, negativeCotanEdges, obtuseTriangles, sameDirectionEdges;
};

class MeshCheckSources : public ::testing::TestWithParam<TableRow> {};

TEST_P(MeshCheckSources, MatchesTheTable) {
  ARAP_REQUIRE_SHARED();
  const TableRow& row = GetParam();
  arap::Result<Mesh> mesh = arap::readMesh(test::sharedDir() / "meshes" / row.mesh);
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  const MeshReport r = checkMesh(*mesh);
  EXPECT_EQ(r.vertices, row.vertices);
  EXPECT_EQ(r.faces, row.faces);
  EXPECT_EQ(r.components, row.components);
  EXPECT_EQ(r.boundaryLoops, row.boundaryLoops);
  EXPECT_EQ(r.nonManifoldEdges, row.nonManifoldEdges);
  EXPECT_EQ(r.nonManifoldVertices, row.nonManifoldVertices);
  EXPECT_EQ(r.genus, row.genus);
  EXPECT_EQ(r.edges, row.edges);
  EXPECT_EQ(r.negativeCotanEdges, row.negativeCotanEdges);
  EXPECT_EQ(r.obtuseTriangles, row.obtuseTriangles);
  EXPECT_EQ(r.sameDirectionEdges, row.sameDirectionEdges);
  // SOURCES.md: no mesh has unreferenced vertices, degenerate faces or duplicate faces.
  EXPECT_EQ(r.unreferencedVertices, 0u);
  EXPECT_EQ(r.degenerateFaces, 0u);
  EXPECT_EQ(r.duplicateFaces, 0u);
}

INSTANTIATE_TEST_SUITE_P(
    Table, MeshCheckSources,
    ::testing::Values(
        TableRow{"armadillo_1k.obj", 864, 1724, 1, 0, 0, 0, 0, 2586, 101, 366, 0},
        TableRow{"bar3.obj", 120, 216, 1, 2, 0, 0, 0, 336, 0, 0, 0},
        TableRow{"cactus_small.obj", 620, 1236, 1, 0, 0, 0, 0, 1854, 4, 225, 0},
        TableRow{"cylinder_small.obj", 600, 1160, 1, 2, 0, 0, 0, 1760, 0, 0, 0},
        // dino: 8 directed edges used twice in the same direction.
        TableRow{"dino.obj", 14066, 28136, 1, 0, 4, 6, std::nullopt, 42200, 1511, 10087, 8},
        TableRow{"dino_manifold.obj", 14076, 28136, 1, 2, 0, 0, 0, 42212, 1511, 10087, 0},
        TableRow{"indorelax.obj", 12128, 24260, 1, 0, 0, 0, 2, 36390, 0, 0, 0},
        TableRow{"square_21.obj", 441, 800, 1, 1, 0, 0, 0, 1240, 0, 0, 0},
        TableRow{"square_21_spikes.obj", 441, 800, 1, 1, 0, 0, 0, 1240, 20, 20, 0}),
    [](const ::testing::TestParamInfo<TableRow>& param) {
      std::string name = param.param.mesh;
      return name.substr(0, name.find('.'));
    });

}  // namespace
