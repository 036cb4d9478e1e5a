#pragma once
// Weights, energy types and the ArapModel: everything about a mesh the solver needs that does
// not depend on the constraints. Built once per mesh and choice of weights and energy.
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "arap/mesh.hpp"
#include "arap/topology.hpp"

namespace arap {

/// Per-edge weights, as defined in the scenario format.
enum class WeightType { Cotan, CotanClamped, Uniform };
/// spokes: Sorkine & Alexa 2007. spokes_and_rims: Chao et al. 2010. sr_arap: spokes plus a
/// term pulling each rotation toward its neighbours' (Levi & Gotsman 2014, CGAL's SRE_ARAP).
/// elements: one rotation per element (a volume's tetrahedra, or a surface's triangles), as
/// libigl's ARAP_ENERGY_TYPE_ELEMENTS.
enum class EnergyType { Spokes, SpokesAndRims, SrArap, Elements };

/// sr_arap's α when a scenario names none (CGAL's default).
inline constexpr double kDefaultSrAlpha = 0.02;

std::optional<WeightType> parseWeightType(std::string_view name);
std::optional<EnergyType> parseEnergyType(std::string_view name);
std::string_view toString(WeightType type);
std::string_view toString(EnergyType type);

/// The elements energy's per-element data. Local edge order: a tetrahedron's edges are
/// (0,1), (0,2), (0,3), (1,2), (1,3), (2,3) (kTetEdges); a triangle's edge k is (k+1, k+2) mod 3,
/// the edge opposite corner k (kTriangleEdges).
struct ElementData {
  int corners = 0;                      // 4 (tetrahedra) or 3 (triangles); 0: energy per vertex
  std::vector<std::uint32_t> vertices;  // #E × corners
  std::vector<double> weights;          // #E × edgesPerElement(), c^t_ij in local edge order
  // CSR: the elements around vertex i are ids[offsets[i] .. offsets[i+1]).
  std::vector<std::uint32_t> offsets;  // #V + 1
  std::vector<std::uint32_t> ids;      // corners × #E
  std::size_t count() const { return corners == 0 ? 0 : vertices.size() / corners; }
  int edgesPerElement() const { return corners == 4 ? 6 : corners; }
};

inline constexpr int kTetEdges[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};
inline constexpr int kTriangleEdges[3][2] = {{1, 2}, {2, 0}, {0, 1}};

struct ArapModel {
  Mesh rest;
  Topology topology;
  WeightType weightType = WeightType::Cotan;
  EnergyType energyType = EnergyType::Spokes;
  // Weight of each one-ring entry (i, j), aligned with topology.neighbors and symmetric. For
  // spokes it is w_ij; for spokes_and_rims it is Σ_f c^f_ij, the weight of the Laplacian.
  std::vector<double> edgeWeights;
  // spokes_and_rims only: c^f for the edge opposite corner k of face f, at 3f + k. Empty for
  // spokes.
  std::vector<double> cornerWeights;
  // sr_arap only (empty otherwise): c_i = α·A / |N(i)| per vertex, with A the total rest area.
  // The local step adds c_i Σ_{j∈N(i)} R_jᵀ to vertex i's covariance, and the energy gains
  // Σ_i c_i Σ_{j∈N(i)} ‖R_i − R_j‖²_F.
  double srAlpha = 0;
  std::vector<double> rotationSmoothing;
  // 3, or 2 for a planar mesh (every rest vertex has the same z): rotations are then about z,
  // fitted to the xy block of the covariance, stored as 3×3 with R(2,2) = 1 and a zero z row
  // and column, so the pose stays in its plane.
  int dimension = 3;
  // elements only (corners == 0 otherwise).
  ElementData elements;

  /// How many rotations a local step fits: #V, or #E for the elements energy.
  std::size_t rotationCount() const {
    return elements.corners != 0 ? elements.count() : rest.vertexCount();
  }
};

/// Computes the topology and weights. The mesh must be valid (indices in range). `srAlpha` is
/// used by sr_arap only. `dimension` is 3, or 2 for a planar mesh (see isPlanar). On a volume
/// mesh the weights are volumetric cotangents over the tetrahedra; spokes_and_rims and sr_arap
/// are not defined there (checkModelOptions says so).
ArapModel buildModel(Mesh rest, WeightType weights, EnergyType energy,
                     double srAlpha = kDefaultSrAlpha, int dimension = 3);

/// Empty when the energy, weights and dimension suit the mesh; otherwise what is wrong (e.g.
/// "spokes_and_rims is not defined on a tetrahedral mesh").
std::string checkModelOptions(const Mesh& rest, EnergyType energy, int dimension);

/// True when the mesh is a surface (no tetrahedra) and every vertex has the same z.
bool isPlanar(const Mesh& mesh);

/// c^t_ij of the six edges of tetrahedron t, in kTetEdges order: (1/6) l_kl cot θ_kl, with kl
/// the edge opposite ij and θ_kl the dihedral angle at kl (libigl's cotmatrix for tetrahedra).
void tetCotangents(const Positions& p, const Tetrahedra& t, std::vector<double>& out);

/// ½ cot of the angle at corner k of face f, for the three corners (no clamping).
void halfCotangents(const Positions& p, const Triangles& t, std::vector<double>& out);

}  // namespace arap
