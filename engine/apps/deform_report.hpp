#pragma once
// The report of a deformation, as `arap deform --report` writes it: one function for the CLI and
// the Python module, so that both give the same fields with the same meaning.
#include <cstddef>
#include <string>
#include <vector>

#include "arap/deformer.hpp"
#include "arap/model.hpp"
#include "arap/multires.hpp"

namespace app {

struct DeformResult;

struct DeformReport {
  std::string scenario;  // the scenario's name
  std::string mesh;      // the mesh file's path
  std::size_t vertices = 0;
  std::size_t faces = 0;
  std::size_t freeVertices = 0;
  arap::EnergyType energyType = arap::EnergyType::Spokes;
  arap::WeightType weightType = arap::WeightType::Cotan;
  std::string backend;   // "cpu" or "gpu": the local step that ended the solve
  std::string fallback;  // why the GPU step gave way to the CPU mid-run; empty when it did not
  std::string polish;    // set when the CPU step finished a float step's solve in double
  std::string solver;
  double factorizeMs = 0;
  std::string ordering;
  arap::Acceleration acceleration = arap::Acceleration::Lbfgs;
  int accelWindow = 5;
  double tolerance = 0;
  bool converged = false;
  std::vector<arap::IterationStats> iterations;
  // The multiresolution start, coarsest level first and the fine level last; empty when off.
  std::vector<arap::MultiresLevelStats> multires;
  std::string multiresReason;
  double energy = 0;  // final, rotations refit, computed in double on the CPU
};

/// The report's fields of a finished `deformScenario` run.
DeformReport reportOf(const DeformResult& result);

/// The report as indented JSON text, ending in a newline (the `--report` file).
std::string reportJson(const DeformReport& report);

}  // namespace app
