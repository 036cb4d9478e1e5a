#pragma once
// Weights, energy types and the ArapModel: everything about a mesh the solver needs that does
// not depend on the constraints. Built once per mesh and choice of weights and energy.
#include <optional>
#include <string_view>
#include <vector>

#include "arap/mesh.hpp"
#include "arap/topology.hpp"

namespace arap {

/// Per-edge weights, as defined in the scenario format.
enum class WeightType { Cotan, CotanClamped, Uniform };
/// spokes: Sorkine & Alexa 2007. spokes_and_rims: Chao et al. 2010. sr_arap: spokes plus a
/// term pulling each rotation toward its neighbours' (Levi & Gotsman 2014, CGAL's SRE_ARAP).
enum class EnergyType { Spokes, SpokesAndRims, SrArap };

/// sr_arap's α when a scenario names none (CGAL's default).
inline constexpr double kDefaultSrAlpha = 0.02;

std::optional<WeightType> parseWeightType(std::string_view name);
std::optional<EnergyType> parseEnergyType(std::string_view name);
std::string_view toString(WeightType type);
std::string_view toString(EnergyType type);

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
};

/// Computes the topology and weights. The mesh must be valid (indices in range). `srAlpha` is
/// used by sr_arap only.
ArapModel buildModel(Mesh rest, WeightType weights, EnergyType energy,
                     double srAlpha = kDefaultSrAlpha);

/// ½ cot of the angle at corner k of face f, for the three corners (no clamping).
void halfCotangents(const Positions& p, const Triangles& t, std::vector<double>& out);

}  // namespace arap
