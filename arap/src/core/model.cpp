#include "arap/model.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

namespace arap {

std::optional<WeightType> parseWeightType(std::string_view name) {
  if (name == "cotan") return WeightType::Cotan;
  if (name == "cotan_clamped") return WeightType::CotanClamped;
  if (name == "uniform") return WeightType::Uniform;
  return std::nullopt;
}

std::optional<EnergyType> parseEnergyType(std::string_view name) {
  if (name == "spokes") return EnergyType::Spokes;
  if (name == "spokes_and_rims") return EnergyType::SpokesAndRims;
  if (name == "sr_arap") return EnergyType::SrArap;
  if (name == "elements") return EnergyType::Elements;
  return std::nullopt;
}

std::string_view toString(WeightType type) {
  switch (type) {
    case WeightType::Cotan:
      return "cotan";
    case WeightType::CotanClamped:
      return "cotan_clamped";
    case WeightType::Uniform:
      return "uniform";
  }
  return "?";
}

std::string_view toString(EnergyType type) {
  switch (type) {
    case EnergyType::Spokes:
      return "spokes";
    case EnergyType::SpokesAndRims:
      return "spokes_and_rims";
    case EnergyType::SrArap:
      return "sr_arap";
    case EnergyType::Elements:
      return "elements";
  }
  return "?";
}

void halfCotangents(const Positions& p, const Triangles& t, std::vector<double>& out) {
  out.resize(static_cast<std::size_t>(t.rows()) * 3);
  for (Eigen::Index f = 0; f < t.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d a = p.row(t(f, k));
      const Eigen::Vector3d u = Eigen::Vector3d(p.row(t(f, (k + 1) % 3))) - a;
      const Eigen::Vector3d v = Eigen::Vector3d(p.row(t(f, (k + 2) % 3))) - a;
      const double sine = u.cross(v).norm();
      // A zero-area face has no meaningful angle: it contributes nothing rather than ±inf.
      out[3 * f + k] = sine > 0 ? 0.5 * u.dot(v) / sine : 0.0;
    }
}

bool isPlanar(const Mesh& mesh) {
  if (mesh.isVolume() || mesh.positions.rows() == 0) return false;
  const double z = mesh.positions(0, 2);
  return (mesh.positions.col(2).array() == z).all();
}

std::string checkModelOptions(const Mesh& rest, EnergyType energy, int dimension) {
  if (dimension != 2 && dimension != 3)
    return "dimension " + std::to_string(dimension) + " (2 or 3)";
  if (rest.isVolume() && (energy == EnergyType::SpokesAndRims || energy == EnergyType::SrArap))
    return std::string(toString(energy)) +
           " is not defined on a tetrahedral mesh (spokes or elements)";
  if (dimension == 2 && rest.isVolume()) return "dimension 2 on a tetrahedral mesh";
  if (dimension == 2 && !isPlanar(rest))
    return "dimension 2 on a mesh that is not planar (its vertices' z differ)";
  return {};
}

namespace {

// c_i = α·A / |N(i)| (the smoothing coefficient of sr_arap, as CGAL's SRE_ARAP computes it).
std::vector<double> rotationSmoothing(const Mesh& rest, const Topology& topo, double alpha) {
  double area = 0;
  for (Eigen::Index f = 0; f < rest.triangles.rows(); ++f) {
    const Eigen::Vector3d a = rest.positions.row(rest.triangles(f, 0));
    const Eigen::Vector3d b = rest.positions.row(rest.triangles(f, 1));
    const Eigen::Vector3d c = rest.positions.row(rest.triangles(f, 2));
    area += 0.5 * (b - a).cross(c - a).norm();
  }
  std::vector<double> out(topo.vertexCount(), 0.0);
  for (std::uint32_t i = 0; i < out.size(); ++i)
    if (topo.degree(i) > 0) out[i] = alpha * area / topo.degree(i);
  return out;
}

}  // namespace

void tetCotangents(const Positions& p, const Tetrahedra& t, std::vector<double>& out) {
  out.resize(static_cast<std::size_t>(t.rows()) * 6);
  for (Eigen::Index e = 0; e < t.rows(); ++e) {
    // (1/6) l_kl cot θ_kl equals −V ∇φ_i·∇φ_j (the P1 stiffness entry, with φ the barycentric
    // coordinates and V the volume), which avoids the angles. The gradients of φ1..φ3 are the
    // rows of D⁻¹ with D's columns the edges from corner 0; φ0 = 1 − φ1 − φ2 − φ3.
    const Eigen::Vector3d p0 = p.row(t(e, 0));
    Eigen::Matrix3d d;
    for (int k = 0; k < 3; ++k) d.col(k) = Eigen::Vector3d(p.row(t(e, k + 1))) - p0;
    const double det = d.determinant();
    double* c = out.data() + 6 * e;
    // A flat tetrahedron has no meaningful dihedral angles: it contributes nothing.
    if (!(std::abs(det) > 0)) {
      std::fill(c, c + 6, 0.0);
      continue;
    }
    const Eigen::Matrix3d inv = d.inverse();
    Eigen::Matrix<double, 4, 3> grad;
    grad.bottomRows<3>() = inv;
    grad.row(0) = -inv.colwise().sum();
    const double volume = std::abs(det) / 6.0;
    for (int k = 0; k < 6; ++k)
      c[k] = -volume * grad.row(kTetEdges[k][0]).dot(grad.row(kTetEdges[k][1]));
  }
}

namespace {

// The vertex-to-element CSR of the elements energy.
void buildElementRings(std::size_t vertexCount, ElementData& el) {
  el.offsets.assign(vertexCount + 1, 0);
  for (std::uint32_t v : el.vertices) ++el.offsets[v + 1];
  for (std::size_t i = 0; i < vertexCount; ++i) el.offsets[i + 1] += el.offsets[i];
  el.ids.resize(el.vertices.size());
  std::vector<std::uint32_t> fill(el.offsets.begin(), el.offsets.end() - 1);
  const auto corners = static_cast<std::size_t>(el.corners);
  for (std::size_t c = 0; c < el.vertices.size(); ++c)
    el.ids[fill[el.vertices[c]]++] = static_cast<std::uint32_t>(c / corners);
}

// The elements energy's c^t per element edge: cotangents (clamped at 0 one by one for
// cotan_clamped, as spokes_and_rims clamps each face term), or a constant for uniform: 1 per
// tetrahedron edge, ½ per triangle edge (so an interior edge of a triangle mesh sums to 1, as
// for spokes).
ElementData elementData(const Mesh& rest, WeightType weights) {
  ElementData el;
  const bool tets = rest.isVolume();
  el.corners = tets ? 4 : 3;
  const Eigen::Index rows = tets ? rest.tetrahedra.rows() : rest.triangles.rows();
  el.vertices.resize(static_cast<std::size_t>(rows) * el.corners);
  for (Eigen::Index e = 0; e < rows; ++e)
    for (int k = 0; k < el.corners; ++k)
      el.vertices[e * el.corners + k] = tets ? rest.tetrahedra(e, k) : rest.triangles(e, k);
  if (weights == WeightType::Uniform)
    el.weights.assign(static_cast<std::size_t>(rows) * el.edgesPerElement(), tets ? 1.0 : 0.5);
  else if (tets)
    tetCotangents(rest.positions, rest.tetrahedra, el.weights);
  else
    halfCotangents(rest.positions, rest.triangles, el.weights);  // edge k is opposite corner k
  if (weights == WeightType::CotanClamped)
    for (double& w : el.weights) w = std::max(0.0, w);
  buildElementRings(rest.vertexCount(), el);
  return el;
}

// Σ_t c^t_ij into the one-ring entries (i, j) and (j, i).
void addElementWeights(const ElementData& el, const Topology& topo, std::vector<double>& out) {
  const int edges = el.edgesPerElement();
  const auto& local = el.corners == 4 ? kTetEdges : kTriangleEdges;
  for (std::size_t t = 0; t < el.count(); ++t)
    for (int k = 0; k < edges; ++k) {
      const std::uint32_t a = el.vertices[t * el.corners + local[k][0]];
      const std::uint32_t b = el.vertices[t * el.corners + local[k][1]];
      const std::uint32_t e = topo.find(a, b);
      if (e == UINT32_MAX) continue;  // a degenerate element repeating a vertex
      out[e] += el.weights[t * edges + k];
      out[topo.reverse[e]] += el.weights[t * edges + k];
    }
}

// Spokes weights of a volume: w_ij = Σ_{t∋ij} c^t_ij, clamped after the sum for cotan_clamped.
void volumeSpokesWeights(ArapModel& model) {
  if (model.weightType == WeightType::Uniform) {
    model.edgeWeights.assign(model.topology.neighbors.size(), 1.0);
    return;
  }
  ElementData el = elementData(model.rest, WeightType::Cotan);
  model.edgeWeights.assign(model.topology.neighbors.size(), 0.0);
  addElementWeights(el, model.topology, model.edgeWeights);
  if (model.weightType == WeightType::CotanClamped)
    for (double& w : model.edgeWeights) w = std::max(0.0, w);
}

}  // namespace

ArapModel buildModel(Mesh rest, WeightType weights, EnergyType energy, double srAlpha,
                     int dimension) {
  ArapModel model;
  model.dimension = dimension;
  model.topology = buildTopology(rest.vertexCount(), rest.triangles, rest.tetrahedra);
  model.weightType = weights;
  model.energyType = energy;
  model.rest = std::move(rest);
  if (energy == EnergyType::Elements) {
    model.elements = elementData(model.rest, weights);
    model.edgeWeights.assign(model.topology.neighbors.size(), 0.0);
    addElementWeights(model.elements, model.topology, model.edgeWeights);
    return model;
  }
  if (model.rest.isVolume()) {
    // spokes_and_rims and sr_arap are refused by checkModelOptions; spokes weights serve them.
    volumeSpokesWeights(model);
    return model;
  }
  if (energy == EnergyType::SrArap) {
    model.srAlpha = srAlpha;
    model.rotationSmoothing = rotationSmoothing(model.rest, model.topology, srAlpha);
  }
  const bool spokes = energy != EnergyType::SpokesAndRims;  // sr_arap has the spokes weights
  const Topology& topo = model.topology;
  const Triangles& tri = model.rest.triangles;

  std::vector<double> half;
  if (weights != WeightType::Uniform) halfCotangents(model.rest.positions, tri, half);

  model.edgeWeights.assign(topo.neighbors.size(), 0.0);
  if (spokes && weights == WeightType::Uniform) {
    std::fill(model.edgeWeights.begin(), model.edgeWeights.end(), 1.0);
    return model;
  }

  // c^f for the edge opposite each corner; for spokes this is summed into w_ij and clamped
  // after the sum, for spokes_and_rims each face term is clamped on its own (Chao et al. 2010).
  std::vector<double> corner(static_cast<std::size_t>(tri.rows()) * 3);
  for (std::size_t c = 0; c < corner.size(); ++c) {
    if (weights == WeightType::Uniform)
      corner[c] = 0.5;
    else if (weights == WeightType::CotanClamped && energy == EnergyType::SpokesAndRims)
      corner[c] = std::max(0.0, half[c]);
    else
      corner[c] = half[c];
  }
  for (Eigen::Index f = 0; f < tri.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = tri(f, (k + 1) % 3), b = tri(f, (k + 2) % 3);
      const std::uint32_t e = topo.find(a, b);
      if (e == UINT32_MAX) continue;  // a degenerate face repeating a vertex
      model.edgeWeights[e] += corner[3 * f + k];
      model.edgeWeights[topo.reverse[e]] += corner[3 * f + k];
    }
  if (spokes && weights == WeightType::CotanClamped)
    for (double& w : model.edgeWeights) w = std::max(0.0, w);
  if (energy == EnergyType::SpokesAndRims) model.cornerWeights = std::move(corner);
  return model;
}

}  // namespace arap
