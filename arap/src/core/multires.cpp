// The multiresolution start (see multires.hpp): meshoptimizer's simplifier makes the levels,
// a multi-source Dijkstra over each finer level's edges gives every vertex its parent, and the
// coarse solves run coarsest first, each carried up by the parents' rotations.
#include "arap/multires.hpp"
#include "stopwatch.hpp"

#include <algorithm>
#include <chrono>
#include <functional>
#include <limits>
#include <queue>
#include <utility>

#include <meshoptimizer.h>

#include "arap/trace.hpp"

namespace arap {

namespace {

using detail::Clock;
using detail::msSince;

// The simplifier's error bound, relative to the mesh's extent. It is not what stops it: the
// target triangle count is. meshoptimizer collapses the cheapest edges first, so a loose bound
// only lets it reach the count where a tight one would stop early on a curved mesh.
constexpr float kSimplifyError = 1.0f;

// A simplification that keeps more than this share of the vertices stalled (a mesh of many
// small components, or one the simplifier cannot reduce without changing its topology): no
// coarser level is made from it.
constexpr double kStalled = 0.6;

// Level k − 1's triangles simplified to about 1/ratio of them; returns the triangles (ids of
// level k − 1). A component the simplifier removed whole keeps its triangles unchanged, so
// that every vertex of level k − 1 with a face has a parent on its own component.
std::vector<std::uint32_t> simplify(const ArapModel& finer, double ratio) {
  const Mesh& mesh = finer.rest;
  const std::size_t n = mesh.vertexCount();
  std::vector<float> positions(3 * n);
  for (std::size_t i = 0; i < 3 * n; ++i)
    positions[i] = static_cast<float>(mesh.positions.data()[i]);
  std::vector<unsigned int> indices(mesh.triangles.data(),
                                    mesh.triangles.data() + 3 * mesh.faceCount());
  const std::size_t target =
      3 * std::max<std::size_t>(1, static_cast<std::size_t>(mesh.faceCount() / ratio));
  std::vector<unsigned int> out(indices.size());
  out.resize(meshopt_simplify(out.data(), indices.data(), indices.size(), positions.data(), n,
                              3 * sizeof(float), target, kSimplifyError, 0, nullptr));

  const Topology& topo = finer.topology;
  std::vector<std::uint8_t> kept(topo.componentCount, 0);
  for (unsigned int v : out) kept[topo.component[v]] = 1;
  for (std::size_t f = 0; f < mesh.faceCount(); ++f) {
    const std::uint32_t a = mesh.triangles(f, 0);
    if (kept[topo.component[a]]) continue;
    for (int c = 0; c < 3; ++c) out.push_back(mesh.triangles(f, c));
  }
  return out;
}

// For every vertex of `topo`, the nearest source along the edges (rest lengths), as the
// source's index in `sources`; kNoParent where no source is reachable.
std::vector<std::uint32_t> nearestSource(const Topology& topo, const Positions& rest,
                                         const std::vector<std::uint32_t>& sources) {
  const std::size_t n = topo.vertexCount();
  std::vector<double> distance(n, std::numeric_limits<double>::infinity());
  std::vector<std::uint32_t> owner(n, kNoParent);
  using Entry = std::pair<double, std::uint32_t>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> queue;
  for (std::uint32_t s = 0; s < sources.size(); ++s) {
    distance[sources[s]] = 0;
    owner[sources[s]] = s;
    queue.emplace(0.0, sources[s]);
  }
  while (!queue.empty()) {
    const auto [d, i] = queue.top();
    queue.pop();
    if (d > distance[i]) continue;
    for (std::uint32_t e = topo.offsets[i]; e < topo.offsets[i + 1]; ++e) {
      const std::uint32_t j = topo.neighbors[e];
      const double next = d + (rest.row(i) - rest.row(j)).norm();
      if (next < distance[j]) {
        distance[j] = next;
        owner[j] = owner[i];
        queue.emplace(next, j);
      }
    }
  }
  return owner;
}

WeightType coarseWeights(WeightType fine) {
  return fine == WeightType::Cotan ? WeightType::CotanClamped : fine;
}

}  // namespace

std::optional<MultiresMode> parseMultiresMode(std::string_view name) {
  if (name == "auto") return MultiresMode::Auto;
  if (name == "on") return MultiresMode::On;
  if (name == "off") return MultiresMode::Off;
  return std::nullopt;
}

std::string_view toString(MultiresMode mode) {
  switch (mode) {
    case MultiresMode::Auto:
      return "auto";
    case MultiresMode::On:
      return "on";
    case MultiresMode::Off:
      return "off";
  }
  return "?";
}

std::string multiresAutoDeclines(std::size_t vertices, Acceleration acceleration) {
  if (vertices < kMultiresAutoVertices)
    return "auto: " + std::to_string(vertices) + " vertices, below " +
           std::to_string(kMultiresAutoVertices);
  if (acceleration == Acceleration::Lbfgs)
    return "auto: off with lbfgs (from the rest pose it converges sooner, to the fixed point "
           "plain iterations head for)";
  return {};
}

std::string multiresRefusal(const ArapModel& model) {
  if (model.rest.isVolume()) return "not for tetrahedral meshes";
  if (model.energyType == EnergyType::Elements) return "not for the elements energy";
  if (model.dimension == 2) return "not for planar (dimension 2) models";
  return {};
}

std::shared_ptr<const Hierarchy> Hierarchy::build(const ArapModel& fine,
                                                  const HierarchyOptions& options) {
  trace::Scope span("hierarchy", "setup");
  std::shared_ptr<Hierarchy> h(new Hierarchy(fine));
  h->levels_.emplace_back();  // level 0: the fine model itself
  if (!multiresRefusal(fine).empty()) return h;
  const double ratio = std::max(options.ratio, 1.5);
  const std::size_t coarsest = std::max<std::size_t>(options.coarsest, 16);
  for (;;) {
    const std::size_t k = h->levels_.size();
    const ArapModel& finer = h->model(k - 1);
    const std::size_t n = finer.rest.vertexCount();
    if (static_cast<double>(n) < 2.0 * static_cast<double>(coarsest)) break;
    const auto start = Clock::now();
    // Aim at n / ratio vertices, but not below `coarsest`.
    const double step = std::min(ratio, static_cast<double>(n) / static_cast<double>(coarsest));
    const std::vector<std::uint32_t> triangles = simplify(finer, step);

    HierarchyLevel level;
    std::vector<std::uint32_t> local(n, kNoParent);  // level k − 1 id → level k id
    for (std::uint32_t v : triangles) local[v] = 0;
    for (std::uint32_t v = 0; v < n; ++v)
      if (local[v] != kNoParent) {
        local[v] = static_cast<std::uint32_t>(level.finer.size());
        level.finer.push_back(v);
      }
    const std::size_t m = level.finer.size();
    if (static_cast<double>(m) > kStalled * static_cast<double>(n)) break;

    Mesh mesh;
    mesh.positions.resize(static_cast<Eigen::Index>(m), 3);
    for (std::size_t i = 0; i < m; ++i)
      mesh.positions.row(i) = finer.rest.positions.row(level.finer[i]);
    mesh.triangles.resize(static_cast<Eigen::Index>(triangles.size() / 3), 3);
    for (std::size_t c = 0; c < triangles.size(); ++c)
      mesh.triangles.data()[c] = local[triangles[c]];

    level.parent = nearestSource(finer.topology, finer.rest.positions, level.finer);
    level.finest.resize(m);
    for (std::size_t i = 0; i < m; ++i)
      level.finest[i] = k == 1 ? level.finer[i] : h->levels_[k - 1].finest[level.finer[i]];
    level.model =
        buildModel(std::move(mesh), coarseWeights(fine.weightType), fine.energyType, fine.srAlpha);
    level.ordering = computeOrdering(level.model);
    level.ms = msSince(start);
    h->ms_ += level.ms;
    h->levels_.push_back(std::move(level));
  }
  return h;
}

Constraints constraintsOnLevel(const Hierarchy& hierarchy, std::size_t k, const Constraints& fine) {
  if (k == 0) return fine;
  const HierarchyLevel& level = hierarchy.level(k);
  const std::size_t n0 = hierarchy.fine().rest.vertexCount();
  const std::size_t m = level.finest.size();
  std::vector<std::uint32_t> own(n0, kNoParent);  // fine id → level-k id, for kept vertices
  for (std::uint32_t i = 0; i < m; ++i) own[level.finest[i]] = i;
  auto ancestor = [&](std::uint32_t v) {
    for (std::size_t j = 1; j <= k && v != kNoParent; ++j) v = hierarchy.level(j).parent[v];
    return v;
  };

  // Group per level-k vertex: −1 free, 0 fixed, g + 1 handle g. Later groups win, as in
  // Constraints::applyTargets (a vertex fixed and in a handle follows the handle).
  std::vector<int> group(m, -1);
  std::vector<std::uint8_t> isOwn(m, 0);
  auto each = [&](auto&& visit) {
    for (std::uint32_t v : fine.fixed) visit(v, 0);
    for (std::size_t g = 0; g < fine.handles.size(); ++g)
      for (std::uint32_t v : fine.handles[g].vertices) visit(v, static_cast<int>(g) + 1);
  };
  each([&](std::uint32_t v, int g) {
    if (const std::uint32_t i = own[v]; i != kNoParent) {
      group[i] = g;
      isOwn[i] = 1;
    }
  });
  each([&](std::uint32_t v, int g) {
    if (const std::uint32_t i = ancestor(v); i != kNoParent && !isOwn[i]) group[i] = g;
  });

  Constraints out;
  out.handles.resize(fine.handles.size());
  for (std::size_t g = 0; g < fine.handles.size(); ++g)
    out.handles[g].transform = fine.handles[g].transform;
  for (std::uint32_t i = 0; i < m; ++i) {
    if (group[i] == 0)
      out.fixed.push_back(i);
    else if (group[i] > 0)
      out.handles[static_cast<std::size_t>(group[i] - 1)].vertices.push_back(i);
  }
  return out;
}

Positions prolongate(const Hierarchy& hierarchy, std::size_t k, const Positions& coarse,
                     const Rotations& rotations) {
  const HierarchyLevel& level = hierarchy.level(k);
  const Positions& fineRest = hierarchy.model(k - 1).rest.positions;
  const Positions& coarseRest = hierarchy.model(k).rest.positions;
  Positions out = fineRest;
  using RowMat3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
  for (std::size_t i = 0; i < level.parent.size(); ++i) {
    const std::uint32_t c = level.parent[i];
    if (c == kNoParent) continue;
    const Eigen::Map<const RowMat3> r(rotations.data() + 9 * static_cast<std::size_t>(c));
    const Eigen::Vector3d e = (fineRest.row(i) - coarseRest.row(c)).transpose();
    out.row(i) = coarse.row(c) + (r * e).transpose();
  }
  return out;
}

struct MultiresStart::Level {
  std::size_t k = 0;
  std::unique_ptr<ArapModel> reweighted;  // set when the hierarchy's weights were refused
  const ArapModel* model = nullptr;
  std::unique_ptr<LocalStep> local;
  std::unique_ptr<Deformer> deformer;
  double setupMs = 0;
};

MultiresStart::MultiresStart(std::shared_ptr<const Hierarchy> hierarchy,
                             const Constraints& constraints, MultiresOptions options)
    : hierarchy_(std::move(hierarchy)), fine_(constraints), options_(options) {
  trace::Scope span("coarse systems", "setup");
  options_.deformer.tolerance = options.coarseTolerance;
  for (std::size_t k = 1; k < hierarchy_->levelCount(); ++k) {
    auto level = std::make_unique<Level>();
    level->k = k;
    level->model = &hierarchy_->model(k);
    const Constraints onLevel = constraintsOnLevel(*hierarchy_, k, constraints);
    const auto mask = onLevel.constrainedMask(level->model->rest.vertexCount());
    auto system =
        System::build(*level->model, mask, SolverKind::Auto, hierarchy_->level(k).ordering);
    if (!system && level->model->weightType != WeightType::Uniform) {
      const std::string why = system.error().message;
      level->reweighted =
          std::make_unique<ArapModel>(buildModel(level->model->rest, WeightType::Uniform,
                                                 level->model->energyType, level->model->srAlpha));
      level->model = level->reweighted.get();
      system = System::build(*level->model, mask, SolverKind::Auto);
      if (system) note_ += "level " + std::to_string(k) + ": uniform weights (" + why + "); ";
    }
    if (!system) {
      note_ += "levels from " + std::to_string(k) + " dropped (" + system.error().message + ")";
      break;
    }
    level->setupMs += system.value()->factorizeMs();
    level->local = makeCpuLocalStep(*level->model);
    level->deformer = std::make_unique<Deformer>(*level->model, *level->local, options_.deformer);
    level->deformer->setSystem(std::move(system.value()), onLevel);
    levels_.push_back(std::move(level));
  }
}

MultiresStart::~MultiresStart() = default;

double MultiresStart::setupMs(bool withHierarchy) const {
  double ms = withHierarchy ? hierarchy_->ms() : 0.0;
  for (const auto& level : levels_) ms += level->setupMs;
  return ms;
}

Positions MultiresStart::solve(std::vector<MultiresLevelStats>* stats) {
  const ArapModel& fine = hierarchy_->fine();
  Positions pose = fine.rest.positions;
  if (levels_.empty()) {
    fine_.applyTargets(fine.rest.positions, pose);
    return pose;
  }
  Positions rhs;
  Rotations rotations;
  for (std::size_t l = levels_.size(); l-- > 0;) {
    Level& level = *levels_[l];
    trace::Scope span("coarse level", "solve");
    const auto start = Clock::now();
    if (l + 1 == levels_.size())
      level.deformer->resetPose();
    else
      level.deformer->setPositions(pose);
    const auto iterations = level.deformer->run(
        l + 1 == levels_.size() ? options_.coarsestIterations : options_.betweenIterations);
    const Positions& x = level.deformer->positions();
    level.local->fit(x, FitRequest{.rhs = &rhs, .rotations = &rotations});
    pose = prolongate(*hierarchy_, level.k, x, rotations);
    if (stats)
      stats->push_back({.level = level.k,
                        .vertices = level.model->rest.vertexCount(),
                        .iterations = static_cast<int>(iterations.size()),
                        .ms = msSince(start),
                        .setupMs = level.setupMs,
                        .energy = iterations.empty() ? 0.0 : iterations.back().energy,
                        .converged = level.deformer->converged(),
                        .weights = std::string(toString(level.model->weightType))});
  }
  fine_.applyTargets(fine.rest.positions, pose);
  return pose;
}

}  // namespace arap
