#include "arap/deformer.hpp"
#include "stopwatch.hpp"

#include <algorithm>
#include <cassert>
#include <chrono>
#include <cmath>

#include "anderson.hpp"
#include "arap/trace.hpp"
#include "lbfgs.hpp"

namespace arap {

namespace {

using detail::Clock;
using detail::msSince;

// The first iterations after a change move the pose far (igea's bend: 9e-2 of the diagonal in
// the first, 1e-3 by the ninth) while the rotations turn, and the local/global map is far from
// linear there. Anderson's extrapolations of those steps jumped into another basin: on igea
// with cotan weights (12,152 negative) the accelerated run settled at a stable fixed point of
// E = −3.7951e-4 (perturbed by 1e-5 of the diagonal, plain iterations went back to it), 1.2e-2
// of the diagonal from where plain iterations go (−3.8119e-4 after 1000 of them, still
// falling); judging the extrapolation against the plain step's energy instead of the current
// one did not change that. Waiting for the tenth iteration and for the residual to fall to a
// hundredth of the first one's (or to 1e-4 of the diagonal, for a small change such as a
// drag's), the accelerated run stays in the plain iteration's basin: −3.8318e-4 after 300
// iterations, −3.8455e-4 after 900.
constexpr int kPlainIterations = 10;
constexpr double kSettledFraction = 1e-2;
constexpr double kSettledResidual = 1e-4;

// L-BFGS takes bolder steps than Anderson and waits longer: until the residual is a thousandth
// of the first one's (or 1e-4 of the diagonal). On igea with cotan weights, waiting for a
// hundredth as Anderson does, it converged in 532 iterations to the fixed point of E = −3.7951e-4
// that plain iterations leave behind (−3.8119e-4 after 1000 of them); waiting for a thousandth,
// in 783 to E = −3.8466e-4. On igea with cotan_clamped it then converges to the fixed point
// Anderson's runs reach (E = 1.3428519e-4, 716 iterations) rather than to another one. Small
// meshes pay a few plain iterations more (indorelax 130 → 170, bar1 37 → 44).
constexpr double kLbfgsSettledFraction = 1e-3;

// L-BFGS's line search tries the full step and half of it. Measured on igea (bend rule,
// cotan_clamped, window 10): the full step alone converged in 1059 iterations, 545 of them
// accelerated; with the half step too, in 699, 689 accelerated.
constexpr int kLineSearchTrials = 2;

}  // namespace

std::optional<Acceleration> parseAcceleration(std::string_view name) {
  if (name == "none") return Acceleration::None;
  if (name == "anderson") return Acceleration::Anderson;
  if (name == "lbfgs") return Acceleration::Lbfgs;
  return std::nullopt;
}

std::string_view toString(Acceleration acceleration) {
  switch (acceleration) {
    case Acceleration::None:
      return "none";
    case Acceleration::Anderson:
      return "anderson";
    case Acceleration::Lbfgs:
      return "lbfgs";
  }
  return "none";
}

Deformer::Deformer(const ArapModel& model, LocalStep& local, DeformerOptions options)
    : model_(model),
      local_(local),
      options_(options),
      positions_(model.rest.positions),
      anderson_(std::make_unique<detail::Anderson>(options.window)),
      lbfgs_(std::make_unique<detail::Lbfgs>(options.window)),
      monitor_(options.tolerance) {
  const double d = boundingBoxDiagonal(model.rest.positions);
  diagonal_ = d > 0 ? d : 1.0;
  monitor_.setPrecision(local.precision());
}

Deformer::~Deformer() = default;

void Deformer::setOptions(const DeformerOptions& options) {
  if (options.window != options_.window) {
    anderson_ = std::make_unique<detail::Anderson>(options.window);
    lbfgs_ = std::make_unique<detail::Lbfgs>(options.window);
  }
  options_ = options;
  monitor_.setTolerance(options.tolerance);
  changed();
}

Result<void> Deformer::setConstraints(const Constraints& constraints, SolverKind kind) {
  if (auto valid = constraints.validate(model_.rest.vertexCount()); !valid) return valid;
  auto system = System::build(model_, constraints.constrainedMask(model_.rest.vertexCount()), kind);
  if (!system) return system.error();
  setSystem(std::move(system.value()), constraints);
  return {};
}

void Deformer::setSystem(std::shared_ptr<const System> system, const Constraints& constraints) {
  system_ = std::move(system);
  applyTargets(constraints);
  changed();
  gatherFree();
}

void Deformer::setTargets(const Constraints& constraints) {
  applyTargets(constraints);
  // A move of targets alone (a drag) keeps L-BFGS's curvature pairs once its steps have begun:
  // the map's Jacobian changes with the targets only through the rotations, so the pairs still
  // describe it, where starting over gave a drag plain steps only (a frame runs a few
  // iterations, fewer than the wait after a change). The pair across the move is not formed,
  // and the stopping rule starts over as after any change.
  // (L-BFGS steps only with pairs, and every reset of its history goes through changed(), which
  // clears lbfgsStepping_: so while it is set there are pairs to keep.)
  changed(lbfgsStepping_);
}

int Deformer::lbfgsPairs() const {
  return lbfgs_->pairs();
}

void Deformer::applyTargets(const Constraints& constraints) {
  constraints_ = constraints;
  constraints_.applyTargets(model_.rest.positions, positions_);
  if (system_) system_->constrainedTerm(positions_, constrained_);
}

void Deformer::changed(bool keepLbfgsPairs) {
  fitValid_ = false;
  checkPending_ = false;
  sinceChange_ = 0;
  anderson_->reset();
  if (keepLbfgsPairs) {
    lbfgs_->keepPairsOnly();  // and lbfgsStepping_ stays true, through frames of one iteration
  } else {
    lbfgs_->reset();
    lbfgsStepping_ = false;
  }
  carried_ = keepLbfgsPairs;
  monitor_.reset();
}

void Deformer::ensureFit(double& ms) {
  if (fitValid_) return;
  trace::Scope span("local step", "solve");
  const auto start = Clock::now();
  local_.fit(positions_, FitRequest{.rhs = &rhs_, .energy = &energy_});
  ms += msSince(start);
  fitValid_ = true;
}

void Deformer::scatter(const FreeVectors& free) {
  const auto& vertices = system_->freeVertices();
  // A planar model's z is its plane's, exactly: the solve would give it only to round-off, and
  // an extrapolation (whose coefficients sum to 1 only to round-off) likewise.
  const bool planar = model_.dimension == 2;
  const double plane = planar ? model_.rest.positions(0, 2) : 0.0;
  for (std::size_t k = 0; k < vertices.size(); ++k) {
    double* p = positions_.data() + 3 * static_cast<std::size_t>(vertices[k]);
    p[0] = free(k, 0);
    p[1] = free(k, 1);
    p[2] = planar ? plane : free(k, 2);
  }
}

void Deformer::gatherFree() {
  const auto& vertices = system_->freeVertices();
  free_.resize(static_cast<Eigen::Index>(vertices.size()), 3);
  for (std::size_t k = 0; k < vertices.size(); ++k)
    for (int c = 0; c < 3; ++c) free_(k, c) = positions_(vertices[k], c);
}

void Deformer::solvePlain(IterationStats& stats) {
  // G(x_k) = L_ff⁻¹ (b_f − L_fc x_c), from the fit of x_k.
  trace::Scope span("global step", "solve");
  const auto phase = Clock::now();
  const auto& vertices = system_->freeVertices();
  b_.resize(static_cast<Eigen::Index>(vertices.size()), 3);
  for (std::size_t k = 0; k < vertices.size(); ++k) {
    const double* r = rhs_.data() + 3 * static_cast<std::size_t>(vertices[k]);
    b_(k, 0) = r[0] - constrained_(k, 0);
    b_(k, 1) = r[1] - constrained_(k, 1);
    b_(k, 2) = r[2] - constrained_(k, 2);
  }
  system_->solve(b_, image_);
  if (model_.dimension == 2) image_.col(2).setConstant(model_.rest.positions(0, 2));
  stats.globalMs += msSince(phase);
  stats.residual =
      std::sqrt((image_ - free_).squaredNorm() / static_cast<double>(vertices.size())) / diagonal_;
}

void Deformer::moveTo(FreeVectors& free, IterationStats& stats) {
  free_.swap(free);
  scatter(free_);
  fitValid_ = false;
  ensureFit(stats.localMs);
}

IterationStats Deformer::iterate() {
  assert(system_ && "setConstraints or setSystem first");
  trace::Scope span("iteration", "solve");
  const auto start = Clock::now();
  IterationStats stats;
  ensureFit(stats.localMs);  // R(x_k) and b, unless the last iteration already fitted them
  const double energyBefore = energy_;
  solvePlain(stats);
  // Plain steps only while the pose settles after a change (see kPlainIterations).
  if (sinceChange_ == 0) firstResidual_ = stats.residual;
  ++sinceChange_;
  // sr_arap's local step reads the neighbours' previous rotations, so it minimises no single
  // energy and the energy tests below would not be a fair judge: there L-BFGS gives way to
  // Anderson, and an accelerated iterate is kept when its residual ‖G(x) − x‖ is no larger
  // than that of the iterate before it, and otherwise replaced by that iterate's plain image.
  const bool guardByResidual = model_.energyType == EnergyType::SrArap;
  const bool lbfgs = options_.acceleration == Acceleration::Lbfgs && !guardByResidual;
  const double settledFraction = lbfgs ? kLbfgsSettledFraction : kSettledFraction;
  // After a move of targets with the pairs carried through it, only the first step is plain:
  // the quasi-Newton direction there, along the jump the move made, was refused by the line
  // search at each frame of a simulated drag (igea, 51k free vertices), costing two fits. A
  // move that is no small step (its first residual above the floor of the wait, 1e-4 of the
  // diagonal: a typed transform, not a frame of a drag) waits as after any change.
  if (carried_ && sinceChange_ == 1 && stats.residual > kSettledResidual) carried_ = false;
  const bool settling =
      carried_ ? sinceChange_ < 2
               : sinceChange_ < kPlainIterations ||
                     stats.residual > std::max(settledFraction * firstResidual_, kSettledResidual);

  if (guardByResidual && checkPending_) {
    checkPending_ = false;
    if (stats.residual > pendingResidual_) {
      moveTo(pendingImage_, stats);
      solvePlain(stats);
      anderson_->reset();
    }
  }

  // The plain map's contraction along the step that led here, ‖G(x_k) − G(x_{k−1})‖ /
  // ‖x_k − x_{k−1}‖: after a plain step r_k / r_{k−1}, the rate the stopping rule reads off the
  // residuals; after an accelerated one the rate of the map itself, which the residuals of an
  // accelerated sequence understate (see convergence.hpp).
  double plainRate = -1;  // none: the first iteration since a change
  if (sinceChange_ > 1 && previousFree_.rows() == free_.rows()) {
    const double moved = (free_ - previousFree_).norm();
    if (moved > 0) plainRate = (image_ - previousImage_).norm() / moved;
  }
  previousFree_ = free_;
  previousImage_ = image_;

  bool accepted = false;
  if (lbfgs) {
    // A quasi-Newton step with a backtracking line search (lbfgs.hpp): taken when the energy
    // falls enough (Armijo, c₁ = 1e-4) at the full step or at half of it, otherwise the plain
    // step is. The history is kept either way: on igea (bend rule) resetting it at each refusal
    // left most directions refused for the first 500 iterations.
    const auto phase = Clock::now();
    bool step = false;
    {
      trace::Scope accelerating("acceleration", "solve");
      system_->multiply(free_, ax_);
      p_.noalias() = free_ - image_;
      ap_.noalias() = ax_ - b_;
      lbfgs_->record(free_, ax_, p_, ap_);
      step = !settling && lbfgs_->pairs() > 0;
      lbfgsStepping_ = lbfgsStepping_ || step;
      if (step) lbfgs_->direction(p_, direction_);
    }
    stats.accelMs = msSince(phase);
    if (step) {
      // ∇E is a positive multiple of L_ff p (4 for spokes, see the uphill test below).
      const double slope = 4.0 * (ap_.array() * direction_.array()).sum();
      stats.uphill = !(slope < 0);
      double t = 1;
      for (int trial = 0; trial < kLineSearchTrials && !stats.uphill && !accepted; ++trial) {
        extrapolated_.noalias() = free_ + t * direction_;
        scatter(extrapolated_);
        fitValid_ = false;
        ensureFit(stats.localMs);
        accepted = energy_ <= energyBefore + 1e-4 * t * slope;
        t *= 0.5;
      }
      if (accepted) free_.swap(extrapolated_);
    }
  } else if (options_.acceleration != Acceleration::None) {
    auto phase = Clock::now();
    bool have = false;
    {
      trace::Scope accelerating("acceleration", "solve");
      // The history is kept while settling, so extrapolation can start with it.
      have = anderson_->extrapolate(free_, image_, extrapolated_) && !settling;
    }
    stats.accelMs = msSince(phase);
    if (have && extrapolated_.allFinite()) {
      if (guardByResidual) {
        pendingImage_ = image_;
        pendingResidual_ = stats.residual;
        checkPending_ = true;
        moveTo(extrapolated_, stats);
        accepted = true;
      } else {
        // Keep the accelerated iterate only if it does not raise the energy; the plain step
        // never does, so the energy never rises either way. Judging it takes a local step, but
        // one that points uphill need not be judged. With the rotations of x_k held, the
        // energy is a quadratic in the free positions whose minimiser is G(x_k) and whose
        // Hessian is a positive multiple of L_ff, so its gradient at x_k is a positive multiple
        // of −L_ff (G(x_k) − x_k); by the envelope theorem that is also the gradient of
        // E(x) = min_R E(x, R). Measured on the bend benchmark, every extrapolation with a
        // positive slope along it was refused when fitted (dino: 112 of 112 over a run to
        // convergence; igea: 39 of 39 in the first 201 iterations), each costing a local step.
        const auto slope = Clock::now();
        step_.noalias() = image_ - free_;
        proposal_.noalias() = extrapolated_ - free_;
        stats.uphill = system_->form(step_, proposal_) < 0;
        stats.accelMs += msSince(slope);  // part of the acceleration's cost
        if (!stats.uphill) {
          scatter(extrapolated_);
          fitValid_ = false;
          ensureFit(stats.localMs);
          accepted = energy_ <= energyBefore;
        }
        // A refused extrapolation says the history no longer describes the map near x_k
        // (the rotations have moved on): restart it from this step. Measured on the bend
        // benchmark, restarting cut the iterations to convergence by a quarter at indorelax
        // (161 to 122) and those to CGAL's 1000-iteration energy at igea from 239 to 201.
        if (accepted)
          free_.swap(extrapolated_);
        else
          anderson_->reset();
      }
    }
  }
  if (!accepted) moveTo(image_, stats);  // this iteration's energy and the next right-hand side
  stats.accelerated = accepted;
  stats.energy = energy_;
  monitor_.add(stats.residual, plainRate);
  stats.ms = msSince(start);
  return stats;
}

std::vector<IterationStats> Deformer::run(
    int maxIterations, std::optional<double> tolerance,
    const std::function<void(int, const IterationStats&)>& progress) {
  if (tolerance) monitor_.setTolerance(*tolerance);
  std::vector<IterationStats> out;
  for (int k = 0; k < maxIterations && !monitor_.converged() && !monitor_.needsPrecision(); ++k) {
    out.push_back(iterate());
    if (progress) progress(k + 1, out.back());
  }
  if (tolerance) monitor_.setTolerance(options_.tolerance);
  return out;
}

void Deformer::resetPose() {
  setPositions(model_.rest.positions);
}

void Deformer::setPositions(const Positions& positions) {
  assert(positions.rows() == model_.rest.positions.rows());
  positions_ = positions;
  constraints_.applyTargets(model_.rest.positions, positions_);
  if (system_) gatherFree();
  changed();
}

double Deformer::energy() {
  double ms = 0;
  ensureFit(ms);
  return energy_;
}

}  // namespace arap
