// The `arap check` report, and for a volume its tetrahedra's figures. Edges are found by sorting
// the 3F face sides by their vertex pair, so that one pass over equal runs gives every per-edge
// figure (faces per edge, orientation, the cotangent weight) without a hash map; fans and
// components come from union-find.
#include "arap/mesh_check.hpp"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "arap/volume.hpp"

namespace arap {
namespace {

// A face whose longest side is at least 1e12 times its height has, for any purpose here, no
// area: exact zeros are rare in floating point even for collinear corners.
constexpr double kDegenerateRatio = 1e-12;

class UnionFind {
 public:
  explicit UnionFind(std::size_t size) : parent_(size) {
    std::iota(parent_.begin(), parent_.end(), std::uint32_t{0});
  }
  std::uint32_t find(std::uint32_t x) {
    while (parent_[x] != x) {
      parent_[x] = parent_[parent_[x]];  // path halving keeps the trees flat
      x = parent_[x];
    }
    return x;
  }
  void unite(std::uint32_t a, std::uint32_t b) {
    a = find(a);
    b = find(b);
    if (a != b) parent_[std::max(a, b)] = std::min(a, b);
  }

 private:
  std::vector<std::uint32_t> parent_;
};

// One side of a face: the edge opposite corner `corner % 3` of face `corner / 3`.
struct Side {
  std::uint64_t key;  // (smaller vertex << 32) | larger vertex
  std::uint32_t corner;
  bool operator<(const Side& other) const {
    return key != other.key ? key < other.key : corner < other.corner;
  }
};

// A tetrahedron counts as flat when six times its volume is at most this times its longest edge
// cubed (a regular one has about 0.7).
constexpr double kDegenerateTetRatio = 1e-12;

// `onSurface`: the vertices the boundary surface uses. Those only tetrahedra use are interior,
// not unreferenced.
void checkTetrahedra(const Mesh& mesh, const std::vector<bool>& onSurface, MeshReport& report) {
  const Positions& p = mesh.positions;
  const Tetrahedra& t = mesh.tetrahedra;
  assert(t.maxCoeff() < mesh.vertexCount());
  report.tets = mesh.tetCount();
  std::vector<bool> interior(mesh.vertexCount(), false);
  for (Eigen::Index i = 0; i < t.rows(); ++i)
    for (int a = 0; a < 4; ++a) interior[t(i, a)] = !onSurface[t(i, a)];
  report.interiorVertices =
      static_cast<std::size_t>(std::count(interior.begin(), interior.end(), true));
  report.unreferencedVertices -= report.interiorVertices;
  for (Eigen::Index i = 0; i < t.rows(); ++i) {
    double longest = 0;
    for (int a = 0; a < 4; ++a)
      for (int b = a + 1; b < 4; ++b)
        longest = std::max(longest, (p.row(t(i, a)) - p.row(t(i, b))).norm());
    const double volume6 = sixSignedVolume(p, t, i);
    if (std::abs(volume6) <= kDegenerateTetRatio * longest * longest * longest) {
      ++report.degenerateTets;
    } else if (volume6 < 0) {
      ++report.invertedTets;
    }
  }
  const TetFaceCounts faces = countTetFaces(t);
  report.boundaryFaces = faces.boundary;
  report.nonManifoldFaces = faces.nonManifold;
}

}  // namespace

MeshReport checkMesh(const Mesh& mesh) {
  const Positions& p = mesh.positions;
  const Triangles& t = mesh.triangles;
  const std::size_t vertexCount = mesh.vertexCount();
  const std::size_t faceCount = mesh.faceCount();
  assert(faceCount == 0 || t.maxCoeff() < vertexCount);

  MeshReport report;
  report.vertices = vertexCount;
  report.faces = faceCount;

  std::vector<bool> referenced(vertexCount, false);
  std::vector<bool> usable(faceCount, true);          // three distinct corners
  std::vector<double> cotangent(3 * faceCount, 0.0);  // at each corner; 0 on degenerate faces
  std::vector<Side> sides;
  sides.reserve(3 * faceCount);
  UnionFind components(vertexCount);

  for (std::size_t f = 0; f < faceCount; ++f) {
    const auto fi = static_cast<Eigen::Index>(f);
    const std::uint32_t v[3] = {t(fi, 0), t(fi, 1), t(fi, 2)};
    for (std::uint32_t corner : v) referenced[corner] = true;
    components.unite(v[0], v[1]);
    components.unite(v[0], v[2]);
    if (v[0] == v[1] || v[1] == v[2] || v[0] == v[2]) {
      usable[f] = false;
      ++report.degenerateFaces;
      continue;
    }
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = v[(k + 1) % 3];
      const std::uint32_t b = v[(k + 2) % 3];
      sides.push_back({(std::uint64_t{std::min(a, b)} << 32) | std::max(a, b),
                       static_cast<std::uint32_t>(3 * f + static_cast<std::size_t>(k))});
    }

    const Eigen::Vector3d x[3] = {p.row(v[0]).transpose(), p.row(v[1]).transpose(),
                                  p.row(v[2]).transpose()};
    const double doubleArea = (x[1] - x[0]).cross(x[2] - x[0]).norm();
    double longest = 0;
    for (int k = 0; k < 3; ++k) longest = std::max(longest, (x[(k + 1) % 3] - x[k]).squaredNorm());
    if (doubleArea <= kDegenerateRatio * longest) {
      ++report.degenerateFaces;
      continue;
    }
    bool obtuse = false;
    for (int k = 0; k < 3; ++k) {
      const double dot = (x[(k + 1) % 3] - x[k]).dot(x[(k + 2) % 3] - x[k]);
      // cot = cos / sin = (u·w) / |u×w|, and |u×w| is twice the area at every corner.
      cotangent[3 * f + static_cast<std::size_t>(k)] = dot / doubleArea;
      obtuse = obtuse || dot < 0;
    }
    if (obtuse) ++report.obtuseTriangles;
  }

  for (std::size_t v = 0; v < vertexCount; ++v) {
    if (!referenced[v]) {
      ++report.unreferencedVertices;
    } else if (components.find(static_cast<std::uint32_t>(v)) == v) {
      ++report.components;
    }
  }

  // Corners (face, vertex) join into fans across edges with exactly two faces; a vertex with
  // more than one fan is pinched. Non-manifold edges join nothing, so their ends count too.
  UnionFind fans(3 * faceCount);
  UnionFind boundary(vertexCount);
  std::vector<bool> onBoundary(vertexCount, false);
  std::sort(sides.begin(), sides.end());
  auto cornerOf = [&](std::uint32_t faceCorner, std::uint32_t vertex) {
    const std::uint32_t base = faceCorner - faceCorner % 3;
    for (std::uint32_t k = 0; k < 3; ++k)
      if (t(static_cast<Eigen::Index>(base / 3), k) == vertex) return base + k;
    return faceCorner;  // unreachable: the vertex is on that face
  };
  for (std::size_t begin = 0; begin < sides.size();) {
    std::size_t end = begin + 1;
    while (end < sides.size() && sides[end].key == sides[begin].key) ++end;
    const std::size_t count = end - begin;
    const auto a = static_cast<std::uint32_t>(sides[begin].key >> 32);
    const auto b = static_cast<std::uint32_t>(sides[begin].key & 0xffffffffu);
    ++report.edges;

    double weight = 0;
    std::size_t forward = 0;  // faces running a -> b
    for (std::size_t s = begin; s < end; ++s) {
      const std::uint32_t corner = sides[s].corner;
      weight += 0.5 * cotangent[corner];
      const std::uint32_t base = corner - corner % 3;
      const auto face = static_cast<Eigen::Index>(base / 3);
      if (t(face, (corner % 3 + 1) % 3) == a) ++forward;
    }
    if (weight < 0) ++report.negativeCotanEdges;
    // Counted per direction, so an edge with two faces each way counts twice.
    report.sameDirectionEdges += (forward > 1 ? 1 : 0) + (count - forward > 1 ? 1 : 0);

    if (count == 1) {
      ++report.boundaryEdges;
      boundary.unite(a, b);
      onBoundary[a] = true;
      onBoundary[b] = true;
    } else if (count == 2) {
      const std::uint32_t c0 = sides[begin].corner;
      const std::uint32_t c1 = sides[begin + 1].corner;
      fans.unite(cornerOf(c0, a), cornerOf(c1, a));
      fans.unite(cornerOf(c0, b), cornerOf(c1, b));
    } else {
      ++report.nonManifoldEdges;
    }
    begin = end;
  }

  std::vector<std::uint32_t> fanCount(vertexCount, 0);
  for (std::size_t c = 0; c < 3 * faceCount; ++c) {
    if (usable[c / 3] && fans.find(static_cast<std::uint32_t>(c)) == c)
      ++fanCount[t(static_cast<Eigen::Index>(c / 3), static_cast<Eigen::Index>(c % 3))];
  }
  for (std::uint32_t n : fanCount)
    if (n > 1) ++report.nonManifoldVertices;

  // Boundary loops as the cycle rank E - V + C of the boundary-edge graph: that counts two loops
  // touching at one vertex as two, where counting connected pieces would give one.
  std::size_t boundaryVertices = 0;
  std::size_t boundaryPieces = 0;
  for (std::size_t v = 0; v < vertexCount; ++v) {
    if (!onBoundary[v]) continue;
    ++boundaryVertices;
    if (boundary.find(static_cast<std::uint32_t>(v)) == v) ++boundaryPieces;
  }
  report.boundaryLoops = report.boundaryEdges + boundaryPieces - boundaryVertices;

  std::vector<std::array<std::uint32_t, 3>> sorted(faceCount);
  for (std::size_t f = 0; f < faceCount; ++f) {
    const auto fi = static_cast<Eigen::Index>(f);
    sorted[f] = {t(fi, 0), t(fi, 1), t(fi, 2)};
    std::sort(sorted[f].begin(), sorted[f].end());
  }
  std::sort(sorted.begin(), sorted.end());
  for (std::size_t f = 1; f < faceCount; ++f)
    if (sorted[f] == sorted[f - 1]) ++report.duplicateFaces;

  // Euler: V - E + F = 2C - 2g - b for an orientable manifold with b boundary loops.
  const std::size_t usableFaces =
      faceCount - static_cast<std::size_t>(std::count(usable.begin(), usable.end(), false));
  if (report.nonManifoldEdges == 0 && report.nonManifoldVertices == 0 &&
      report.sameDirectionEdges == 0 && usableFaces == faceCount) {
    const auto euler = static_cast<long long>(vertexCount - report.unreferencedVertices) -
                       static_cast<long long>(report.edges) + static_cast<long long>(faceCount);
    const long long twiceGenus = 2 * static_cast<long long>(report.components) - euler -
                                 static_cast<long long>(report.boundaryLoops);
    if (twiceGenus >= 0 && twiceGenus % 2 == 0)
      report.genus = static_cast<std::size_t>(twiceGenus / 2);
  }
  if (mesh.isVolume()) checkTetrahedra(mesh, referenced, report);
  return report;
}

std::string toJson(const MeshReport& r) {
  nlohmann::ordered_json json;
  json["vertices"] = r.vertices;
  json["faces"] = r.faces;
  json["edges"] = r.edges;
  json["components"] = r.components;
  json["boundary_loops"] = r.boundaryLoops;
  json["boundary_edges"] = r.boundaryEdges;
  json["non_manifold_edges"] = r.nonManifoldEdges;
  json["non_manifold_vertices"] = r.nonManifoldVertices;
  json["degenerate_faces"] = r.degenerateFaces;
  json["duplicate_faces"] = r.duplicateFaces;
  json["unreferenced_vertices"] = r.unreferencedVertices;
  json["same_direction_edges"] = r.sameDirectionEdges;
  json["negative_cotan_edges"] = r.negativeCotanEdges;
  json["obtuse_triangles"] = r.obtuseTriangles;
  json["genus"] = r.genus ? nlohmann::ordered_json(*r.genus) : nlohmann::ordered_json(nullptr);
  if (r.tets > 0) {
    json["tets"] = r.tets;
    json["interior_vertices"] = r.interiorVertices;
    json["inverted_tets"] = r.invertedTets;
    json["degenerate_tets"] = r.degenerateTets;
    json["boundary_faces"] = r.boundaryFaces;
    json["non_manifold_faces"] = r.nonManifoldFaces;
    json["manifold_boundary"] = r.manifoldBoundary();
  }
  return json.dump(2);
}

std::string toText(const MeshReport& r) {
  std::ostringstream out;
  auto line = [&out](const char* name, const std::string& value) {
    out << name << std::string(24 - std::char_traits<char>::length(name), ' ') << value << '\n';
  };
  auto number = [&line](const char* name, std::size_t value) { line(name, std::to_string(value)); };
  number("vertices", r.vertices);
  number("faces", r.faces);
  number("edges", r.edges);
  number("components", r.components);
  number("boundary loops", r.boundaryLoops);
  number("boundary edges", r.boundaryEdges);
  number("non-manifold edges", r.nonManifoldEdges);
  number("non-manifold vertices", r.nonManifoldVertices);
  number("degenerate faces", r.degenerateFaces);
  number("duplicate faces", r.duplicateFaces);
  number("unreferenced vertices", r.unreferencedVertices);
  number("same-direction edges", r.sameDirectionEdges);
  number("negative cotan edges", r.negativeCotanEdges);
  number("obtuse triangles", r.obtuseTriangles);
  line("genus", r.genus ? std::to_string(*r.genus) : "n/a (not an oriented manifold)");
  if (r.tets > 0) {
    number("tets", r.tets);
    number("interior vertices", r.interiorVertices);
    number("inverted tets", r.invertedTets);
    number("degenerate tets", r.degenerateTets);
    number("boundary faces", r.boundaryFaces);
    number("non-manifold faces", r.nonManifoldFaces);
    line("manifold boundary", r.manifoldBoundary() ? "yes" : "no");
  }
  return out.str();
}

}  // namespace arap
