#pragma once
// A multiresolution start for large meshes: a hierarchy of coarser meshes, made once per mesh
// (and choice of weights and energy), solved coarsest first; each level's converged pose,
// carried to the level above it, is where that level starts. The finest level is not part of
// this: the caller runs its own Deformer from the pose initialPose() returns, under the usual
// stopping rule, so the result is the fine mesh's own fixed point and only the start differs.
//
// Level 0 is the caller's mesh. Level k ≥ 1 is meshoptimizer's simplification of level k − 1
// to about a quarter of its triangles; its vertices are a subset of level k − 1's (the
// simplifier returns an index buffer over the original vertices), so a coarse vertex has a rest
// position, and a fine id, of its own. Every vertex of level k − 1 is assigned its nearest
// level-k vertex along the mesh's edges (its parent): that carries constraints down and poses
// back up.
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "arap/constraints.hpp"
#include "arap/deformer.hpp"
#include "arap/local_step.hpp"
#include "arap/model.hpp"
#include "arap/result.hpp"
#include "arap/system.hpp"

namespace arap {

/// `--multires`: auto uses the hierarchy from kMultiresAutoVertices vertices unless the
/// acceleration is L-BFGS (see multiresAutoDeclines), on always (if the mesh is large enough to
/// have a coarser level), off never.
enum class MultiresMode { Auto, On, Off };
std::optional<MultiresMode> parseMultiresMode(std::string_view name);
std::string_view toString(MultiresMode mode);

/// auto's threshold. Below it plain Anderson iterations converge in about a second (indorelax,
/// 12k vertices: 122 iterations, 1.1 s) and the coarse levels save little; at 134k they take
/// thousands of iterations (see the README's multiresolution figures).
inline constexpr std::size_t kMultiresAutoVertices = 30000;

/// Why auto does not start a solve of `vertices` vertices with this acceleration from the
/// hierarchy (empty when it does), in the words of the report's reason: below the threshold,
/// or with L-BFGS, which converges from the rest pose sooner and to the fixed point plain
/// iterations head for (igea, bend rule: 760 iterations / 20.3 s from rest, 25.0 s in all from
/// the coarse levels, whose start led to a lower fixed point 4.6e-2 of the diagonal away).
std::string multiresAutoDeclines(std::size_t vertices, Acceleration acceleration);

/// Why the hierarchy cannot serve this model (empty when it can): its simplifier and
/// prolongation know triangle surfaces with one rotation per vertex in 3D, not tetrahedral
/// meshes, the elements energy or planar models. Hierarchy::build keeps only the fine level then.
std::string multiresRefusal(const ArapModel& model);

struct HierarchyOptions {
  double ratio = 4.0;           // each level about this many times coarser than the last
  std::size_t coarsest = 3000;  // no level below about this many vertices
};

struct HierarchyLevel {
  ArapModel model;  // this level's mesh (compact: only the kept vertices), weights and energy
  // Level k ≥ 1 only (empty at level 0):
  std::vector<std::uint32_t> finer;  // #V_k: this level's vertex → its id in level k − 1
  std::vector<std::uint32_t> parent;  // #V_{k−1}: level k − 1's vertex → its nearest vertex here
                                      // (kNoParent where none is reachable: isolated vertices)
  std::vector<std::uint32_t> finest;         // #V_k: this level's vertex → its id in level 0
  std::shared_ptr<const Ordering> ordering;  // of this level's model, once per hierarchy
  double ms = 0;                             // simplification, parents, model and ordering
};

inline constexpr std::uint32_t kNoParent = UINT32_MAX;

class Hierarchy {
 public:
  /// Simplifies `fine` (which must outlive the hierarchy) down to about options.coarsest
  /// vertices. Coarse levels take `cotan_clamped` where the fine mesh has `cotan` (a simplified
  /// mesh has worse triangles, and negative weights there can make L_ff indefinite), and the
  /// fine mesh's energy. A mesh too small for a coarser level gives a hierarchy of one level.
  static std::shared_ptr<const Hierarchy> build(const ArapModel& fine,
                                                const HierarchyOptions& options = {});

  /// Level 0 is the fine model itself (its `model` field is left empty: use fine()).
  std::size_t levelCount() const { return levels_.size(); }
  const HierarchyLevel& level(std::size_t k) const { return levels_[k]; }
  const ArapModel& model(std::size_t k) const { return k == 0 ? fine_ : levels_[k].model; }
  const ArapModel& fine() const { return fine_; }
  /// Time to make every coarse level.
  double ms() const { return ms_; }

 private:
  Hierarchy(const ArapModel& fine) : fine_(fine) {}
  const ArapModel& fine_;
  std::vector<HierarchyLevel> levels_;
  double ms_ = 0;
};

/// The constraints of `fine` (ids of level 0) on level k: a level-k vertex constrained at the
/// fine level keeps its own group; any other level-k vertex that is the level-k ancestor of a
/// constrained fine vertex joins that vertex's group (fixed, or the handle, whose transform is
/// applied to its own rest position). So a handle of one vertex the simplifier removed is still
/// held, by its nearest kept vertex.
Constraints constraintsOnLevel(const Hierarchy& hierarchy, std::size_t k, const Constraints& fine);

struct MultiresLevelStats {
  std::size_t level = 0;
  std::size_t vertices = 0;
  int iterations = 0;
  double ms = 0;       // iterations and the prolongation to the level above
  double setupMs = 0;  // the level's system (factorization)
  double energy = 0;   // converged energy on this level
  bool converged = false;
  std::string weights;  // the level's weights
};

struct MultiresOptions {
  DeformerOptions deformer;       // acceleration and window; tolerance is coarseTolerance
  double coarseTolerance = 1e-5;  // the stopping rule's tolerance on the coarse levels
  // At most this many iterations on the coarsest level, and on each level between it and the
  // finest. Levels between converge slowly too (on igea, 134k, bend rule: the 8k and 34k levels
  // had not met 1e-5 after 1000 iterations each), but what they hand up matters: measured on
  // igea, the fine level reached E = 1.36343e-4 after 200 iterations (59 s in all, 29 s of them
  // on the coarse levels) with 1000 there, and only after 1160 (97 s) with 100.
  int coarsestIterations = 1000;
  int betweenIterations = 1000;
};

/// The coarse levels' solves for one constrained set: systems built on construction (so a
/// change of targets only needs solve() again), then each solve runs coarsest first and
/// returns the pose for level 0.
class MultiresStart {
 public:
  /// Builds level k's system for `constraints`, for each coarse level. A level whose system is
  /// refused with clamped weights is tried with uniform weights; one still refused ends the
  /// hierarchy there (the coarser levels are not used), which `note()` says.
  MultiresStart(std::shared_ptr<const Hierarchy> hierarchy, const Constraints& constraints,
                MultiresOptions options = {});
  ~MultiresStart();
  MultiresStart(const MultiresStart&) = delete;
  MultiresStart& operator=(const MultiresStart&) = delete;

  /// Coarse levels in use (0: none; solve() then returns the rest pose with targets pasted in).
  std::size_t levels() const { return levels_.size(); }
  /// Every coarse level's setup: the hierarchy (when `withHierarchy`) and each system.
  double setupMs(bool withHierarchy = true) const;
  /// Why levels were dropped or reweighted; empty when none was.
  const std::string& note() const { return note_; }

  /// Solves the coarsest level from its rest pose, carries the result up level by level
  /// (iterating at each), and returns the pose for the fine mesh (#V_0 by 3, targets pasted
  /// in). `stats` receives one entry per coarse level, coarsest first.
  Positions solve(std::vector<MultiresLevelStats>* stats = nullptr);

 private:
  struct Level;
  std::shared_ptr<const Hierarchy> hierarchy_;
  Constraints fine_;
  MultiresOptions options_;
  std::vector<std::unique_ptr<Level>> levels_;  // levels_[k − 1] is level k
  std::string note_;
};

/// Carries a pose of level k to level k − 1: each vertex i of level k − 1 follows its parent c
/// rigidly, x_i = x_c + R_c (p_i − p_c), with R_c the rotation the local step fits at c and p
/// the rest positions. Isolated vertices (no parent) keep their rest position.
Positions prolongate(const Hierarchy& hierarchy, std::size_t k, const Positions& coarse,
                     const Rotations& rotations);

}  // namespace arap
