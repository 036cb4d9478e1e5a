#include "arap/topology.hpp"

#include <gtest/gtest.h>

#include "arap/generate.hpp"
#include "arap/scenario.hpp"

namespace {

arap::Mesh twoTrianglesAndAnIsland() {
  arap::Mesh m;
  m.positions.resize(7, 3);
  m.positions << 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 5, 5, 5, 6, 5, 5, 5, 6, 5;
  m.triangles.resize(3, 3);
  m.triangles << 0, 1, 2, 0, 2, 3, 4, 5, 6;
  return m;
}

TEST(Topology, OneRingsAreSortedAndSymmetric) {
  const auto m = twoTrianglesAndAnIsland();
  const auto t = arap::buildTopology(m.vertexCount(), m.triangles);
  ASSERT_EQ(t.offsets.size(), 8u);
  EXPECT_EQ(t.degree(0), 3u);  // 1, 2, 3
  EXPECT_EQ(t.degree(1), 2u);
  EXPECT_EQ(t.degree(2), 3u);
  for (std::uint32_t i = 0; i < 7; ++i)
    for (std::uint32_t e = t.offsets[i]; e < t.offsets[i + 1]; ++e) {
      if (e + 1 < t.offsets[i + 1]) {
        EXPECT_LT(t.neighbors[e], t.neighbors[e + 1]);
      }
      EXPECT_EQ(t.neighbors[t.reverse[e]], i);
    }
  EXPECT_EQ(t.find(1, 3), UINT32_MAX);
  EXPECT_NE(t.find(0, 2), UINT32_MAX);
}

TEST(Topology, FacesAroundVerticesAndComponents) {
  const auto m = twoTrianglesAndAnIsland();
  const auto t = arap::buildTopology(m.vertexCount(), m.triangles);
  EXPECT_EQ(t.faceOffsets[1] - t.faceOffsets[0], 2u);
  EXPECT_EQ(t.faceOffsets[2] - t.faceOffsets[1], 1u);
  EXPECT_EQ(t.componentCount, 2u);
  EXPECT_EQ(t.component[0], t.component[3]);
  EXPECT_NE(t.component[0], t.component[4]);
}

TEST(Topology, TubeIsOneClosedComponent) {
  const auto tube = arap::makeTube(8, 6);
  const auto t = arap::buildTopology(tube.vertexCount(), tube.triangles);
  EXPECT_EQ(t.componentCount, 1u);
  // Closed surface: V − E + F = 2.
  const long edges = static_cast<long>(t.neighbors.size()) / 2;
  EXPECT_EQ(static_cast<long>(tube.vertexCount()) - edges + static_cast<long>(tube.faceCount()), 2);
}

}  // namespace
