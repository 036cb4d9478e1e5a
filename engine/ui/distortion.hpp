#pragma once
// How far the current pose is from rigid, per vertex: what the distortion colour map shows.
#include <vector>

#include "arap/local_step.hpp"
#include "arap/model.hpp"

namespace engine::ui {

/// #V energies e_i = Σ_j w_ij ‖(x_i − x_j) − R_i (p_i − p_j)‖² (x: `pose`, p: rest), with R_i
/// fitted to the pose by `step` (a CPU local step of `model`). Their sum is the spokes energy;
/// for spokes_and_rims and sr_arap it is the spokes form of the same edge weights, which ranks
/// vertices the same way without the rim and smoothing terms.
std::vector<double> vertexEnergies(const arap::ArapModel& model, arap::LocalStep& step,
                                   const arap::Positions& pose);

/// Σ_i Σ_j w_ij ‖p_i − p_j‖² over the rest pose: the energy of collapsing every edge, a scale
/// that makes an energy readable as a fraction (0 rigid, 1 as bad as a collapse).
double restEdgeEnergy(const arap::ArapModel& model);

/// A colour ramp for a share s in [0, 1]: blue (0), green, yellow, red (1); RGB in [0, 1].
void distortionColour(double s, float rgb[3]);

}  // namespace engine::ui
