#include "arap/topology.hpp"

#include <algorithm>
#include <cassert>
#include <limits>
#include <numeric>

namespace arap {

std::uint32_t Topology::find(std::uint32_t i, std::uint32_t j) const {
  auto begin = neighbors.begin() + offsets[i];
  auto end = neighbors.begin() + offsets[i + 1];
  auto it = std::lower_bound(begin, end, j);
  if (it == end || *it != j) return std::numeric_limits<std::uint32_t>::max();
  return static_cast<std::uint32_t>(it - neighbors.begin());
}

namespace {

std::uint32_t findRoot(std::vector<std::uint32_t>& parent, std::uint32_t v) {
  while (parent[v] != v) {
    parent[v] = parent[parent[v]];  // path halving
    v = parent[v];
  }
  return v;
}

// One-rings from cells of `Corners` vertices (#cells × Corners, row-major): every other corner of
// a cell is a neighbour, which for triangles is the edges and for tetrahedra the six edges too.
template <int Corners>
void buildOneRings(std::uint32_t n, const std::uint32_t* cells, std::size_t m, Topology& t) {
  std::vector<std::uint32_t> count(n + 1, 0);
  for (std::size_t c = 0; c < m * Corners; ++c) {
    assert(cells[c] < n);
    count[cells[c]] += Corners - 1;
  }
  std::vector<std::uint32_t> start(n + 1, 0);
  for (std::uint32_t i = 0; i < n; ++i) start[i + 1] = start[i] + count[i];
  std::vector<std::uint32_t> raw(start[n]);
  std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
  for (std::size_t f = 0; f < m; ++f)
    for (int k = 0; k < Corners; ++k)
      for (int o = 1; o < Corners; ++o)
        raw[fill[cells[Corners * f + k]]++] = cells[Corners * f + (k + o) % Corners];

  // Duplicates (an edge shared by several cells) are removed here.
  t.offsets.assign(n + 1, 0);
  t.neighbors.reserve(raw.size() / 2 + n);
  for (std::uint32_t i = 0; i < n; ++i) {
    auto begin = raw.begin() + start[i];
    auto end = raw.begin() + start[i + 1];
    std::sort(begin, end);
    end = std::unique(begin, end);
    for (auto it = begin; it != end; ++it)
      if (*it != i) t.neighbors.push_back(*it);  // a degenerate cell may repeat a vertex
    t.offsets[i + 1] = static_cast<std::uint32_t>(t.neighbors.size());
  }
  t.neighbors.shrink_to_fit();
}

}  // namespace

Topology buildTopology(std::size_t vertexCount, const Triangles& triangles) {
  return buildTopology(vertexCount, triangles, Tetrahedra());
}

Topology buildTopology(std::size_t vertexCount, const Triangles& triangles,
                       const Tetrahedra& tetrahedra) {
  const auto n = static_cast<std::uint32_t>(vertexCount);
  const auto m = static_cast<std::size_t>(triangles.rows());
  Topology t;
  if (tetrahedra.rows() > 0)
    buildOneRings<4>(n, tetrahedra.data(), static_cast<std::size_t>(tetrahedra.rows()), t);
  else
    buildOneRings<3>(n, triangles.data(), m, t);

  t.reverse.resize(t.neighbors.size());
  for (std::uint32_t i = 0; i < n; ++i)
    for (std::uint32_t e = t.offsets[i]; e < t.offsets[i + 1]; ++e)
      t.reverse[e] = t.find(t.neighbors[e], i);

  t.faceOffsets.assign(n + 1, 0);
  for (std::size_t f = 0; f < m; ++f)
    for (int k = 0; k < 3; ++k) ++t.faceOffsets[triangles(f, k) + 1];
  for (std::uint32_t i = 0; i < n; ++i) t.faceOffsets[i + 1] += t.faceOffsets[i];
  t.faceIds.resize(t.faceOffsets[n]);
  std::vector<std::uint32_t> faceFill(t.faceOffsets.begin(), t.faceOffsets.end() - 1);
  for (std::size_t f = 0; f < m; ++f)
    for (int k = 0; k < 3; ++k)
      t.faceIds[faceFill[triangles(f, k)]++] = static_cast<std::uint32_t>(f);

  std::vector<std::uint32_t> parent(n);
  std::iota(parent.begin(), parent.end(), 0u);
  for (std::uint32_t i = 0; i < n; ++i)
    for (std::uint32_t e = t.offsets[i]; e < t.offsets[i + 1]; ++e) {
      std::uint32_t a = findRoot(parent, i), b = findRoot(parent, t.neighbors[e]);
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
  t.component.resize(n);
  std::vector<std::uint32_t> label(n, std::numeric_limits<std::uint32_t>::max());
  for (std::uint32_t i = 0; i < n; ++i) {
    std::uint32_t root = findRoot(parent, i);
    if (label[root] == std::numeric_limits<std::uint32_t>::max()) label[root] = t.componentCount++;
    t.component[i] = label[root];
  }
  return t;
}

}  // namespace arap
