#pragma once
// The shared scenario format (see the README): mesh, energy, weights, fixed vertices, handles.
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "arap/constraints.hpp"
#include "arap/model.hpp"
#include "arap/result.hpp"

namespace arap {

struct Scenario {
  std::string name;
  std::string mesh;  // as written in the file (relative to the shared folder by convention)
  EnergyType energy = EnergyType::Spokes;
  WeightType weights = WeightType::Cotan;
  double srAlpha = kDefaultSrAlpha;  // sr_arap's smoothing weight α (`sr_alpha`)
  // 2 or 3 as the file says; 0 when it says nothing: 2 for a planar surface, else 3 (see
  // resolveDimension, which needs the mesh).
  int dimension = 0;
  Constraints constraints;
  int iterations = 100;
};

/// Parses a scenario; `source` names it in messages ("FILE: what is wrong"). Checks types,
/// finiteness, non-negative indices, non-zero axes and known names; not indices against a mesh
/// (see Constraints::validate).
Result<Scenario> parseScenario(std::string_view json, const std::string& source);
Result<Scenario> loadScenario(const std::filesystem::path& path);
std::string toJson(const Scenario& scenario);

/// The model's dimension for this scenario on `mesh`: the file's, or 2 for a planar surface
/// whose handles stay in its plane and 3 otherwise (a flat sheet bent out of its plane is
/// solved in 3D). Fails when the file asks for 2 on a volume or a mesh that is not planar, or
/// with a handle that leaves the plane (a translation with z ≠ 0, a rotation not about z), or
/// when the energy is not defined on the mesh (spokes_and_rims or sr_arap on a tetrahedral
/// mesh).
Result<int> resolveDimension(const Scenario& scenario, const Mesh& mesh);

/// Resolves the scenario's mesh path against, in order: meshRoot (when not empty), the
/// scenario's folder, that folder's parent. Fails naming every place tried.
Result<std::filesystem::path> resolveMeshPath(const Scenario& scenario,
                                              const std::filesystem::path& scenarioPath,
                                              const std::filesystem::path& meshRoot);

}  // namespace arap
