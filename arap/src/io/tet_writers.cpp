// Writing volume meshes: Medit .mesh, TetGen .node + .ele, Gmsh .msh 4.1, all ASCII. Vertex
// order is kept, so a scenario's indices still name the same vertices in the written file.
#include <cstdint>
#include <string>

#include "mesh_writers.hpp"
#include "number_text.hpp"

namespace arap::detail {
namespace {

void appendRow(std::string& out, const Positions& p, Eigen::Index v) {
  for (int axis = 0; axis < 3; ++axis) {
    if (axis > 0) out += ' ';
    appendNumber(out, p(v, axis));
  }
}

template <class Indices>
void appendIndices(std::string& out, const Indices& rows, Eigen::Index r, std::uint64_t base) {
  for (Eigen::Index k = 0; k < rows.cols(); ++k) {
    if (k > 0) out += ' ';
    appendNumber(out, std::uint64_t{rows(r, k)} + base);
  }
}

}  // namespace

std::string formatMedit(const Mesh& mesh) {
  std::string out;
  out.reserve(mesh.vertexCount() * 64 + (mesh.faceCount() + mesh.tetCount()) * 32 + 128);
  // Version 2: coordinates in double precision.
  out += "MeshVersionFormatted 2\nDimension 3\nVertices\n";
  appendNumber(out, std::uint64_t{mesh.vertexCount()});
  out += '\n';
  for (Eigen::Index v = 0; v < mesh.positions.rows(); ++v) {
    appendRow(out, mesh.positions, v);
    out += " 0\n";
  }
  // A volume's boundary goes in too: viewers such as medit draw the triangles.
  out += "Triangles\n";
  appendNumber(out, std::uint64_t{mesh.faceCount()});
  out += '\n';
  for (Eigen::Index f = 0; f < mesh.triangles.rows(); ++f) {
    appendIndices(out, mesh.triangles, f, 1);
    out += " 0\n";
  }
  if (mesh.isVolume()) {
    out += "Tetrahedra\n";
    appendNumber(out, std::uint64_t{mesh.tetCount()});
    out += '\n';
    for (Eigen::Index t = 0; t < mesh.tetrahedra.rows(); ++t) {
      appendIndices(out, mesh.tetrahedra, t, 1);
      out += " 0\n";
    }
  }
  out += "End\n";
  return out;
}

TetGenText formatTetGen(const Mesh& mesh) {
  // Numbered from 0, like the vertex ids of scenarios; TetGen reads either.
  TetGenText text;
  text.node.reserve(mesh.vertexCount() * 72 + 64);
  appendNumber(text.node, std::uint64_t{mesh.vertexCount()});
  text.node += " 3 0 0\n";
  for (Eigen::Index v = 0; v < mesh.positions.rows(); ++v) {
    appendNumber(text.node, static_cast<std::uint64_t>(v));
    text.node += ' ';
    appendRow(text.node, mesh.positions, v);
    text.node += '\n';
  }
  text.ele.reserve(mesh.tetCount() * 40 + 64);
  appendNumber(text.ele, std::uint64_t{mesh.tetCount()});
  text.ele += " 4 0\n";
  for (Eigen::Index t = 0; t < mesh.tetrahedra.rows(); ++t) {
    appendNumber(text.ele, static_cast<std::uint64_t>(t));
    text.ele += ' ';
    appendIndices(text.ele, mesh.tetrahedra, t, 0);
    text.ele += '\n';
  }
  return text;
}

std::string formatGmsh(const Mesh& mesh) {
  std::string out;
  out.reserve(mesh.vertexCount() * 72 + (mesh.faceCount() + mesh.tetCount()) * 40 + 256);
  const std::uint64_t n = mesh.vertexCount();
  // One entity block of nodes, one of elements: tets (type 4) for a volume, else triangles
  // (type 2). Tags count from 1, as Gmsh writes them.
  out += "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n1 ";
  appendNumber(out, n);
  out += " 1 ";
  appendNumber(out, n);
  out += "\n3 1 0 ";
  appendNumber(out, n);
  out += '\n';
  for (std::uint64_t v = 1; v <= n; ++v) {
    appendNumber(out, v);
    out += '\n';
  }
  for (Eigen::Index v = 0; v < mesh.positions.rows(); ++v) {
    appendRow(out, mesh.positions, v);
    out += '\n';
  }
  out += "$EndNodes\n$Elements\n";
  const bool volume = mesh.isVolume();
  const std::uint64_t count = volume ? mesh.tetCount() : mesh.faceCount();
  out += "1 ";
  appendNumber(out, count);
  out += " 1 ";
  appendNumber(out, count);
  out += volume ? "\n3 1 4 " : "\n2 1 2 ";
  appendNumber(out, count);
  out += '\n';
  for (std::uint64_t e = 0; e < count; ++e) {
    appendNumber(out, e + 1);
    out += ' ';
    const auto row = static_cast<Eigen::Index>(e);
    if (volume) {
      appendIndices(out, mesh.tetrahedra, row, 1);
    } else {
      appendIndices(out, mesh.triangles, row, 1);
    }
    out += '\n';
  }
  out += "$EndElements\n";
  return out;
}

}  // namespace arap::detail
