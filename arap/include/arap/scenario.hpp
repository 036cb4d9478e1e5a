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
  Constraints constraints;
  int iterations = 100;
};

/// Parses a scenario; `source` names it in messages ("FILE: what is wrong"). Checks types,
/// finiteness, non-negative indices, non-zero axes and known names; not indices against a mesh
/// (see Constraints::validate).
Result<Scenario> parseScenario(std::string_view json, const std::string& source);
Result<Scenario> loadScenario(const std::filesystem::path& path);
std::string toJson(const Scenario& scenario);

/// Resolves the scenario's mesh path against, in order: meshRoot (when not empty), the
/// scenario's folder, that folder's parent. Fails naming every place tried.
Result<std::filesystem::path> resolveMeshPath(const Scenario& scenario,
                                              const std::filesystem::path& scenarioPath,
                                              const std::filesystem::path& meshRoot);

}  // namespace arap
