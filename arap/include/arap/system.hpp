#pragma once
// The global step for one constrained set: L_ff p_f = b_f − L_fc x_c, factored once.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <vector>

#include "arap/mesh.hpp"
#include "arap/model.hpp"
#include "arap/result.hpp"

namespace arap {

/// Which sparse Cholesky to use. Auto takes CHOLMOD when the build has it (simplicial LLᵀ for
/// small systems, supernodal LLᵀ for large ones) and falls back to Eigen's SimplicialLDLT
/// otherwise (logged once). Cholmod forces the supernodal factorization.
enum class SolverKind { Auto, Cholmod, CholmodSimplicial, Eigen };

/// Fill-reducing orderings. Halves cuts the mesh by planes, recursively, into a tree of
/// partitions (two or more, from the thread budget: SolverOptions::partitions), orders each
/// partition with AMD (in parallel) and puts the separators after them, deepest first, so that
/// a System can factor the partitions on several cores (see System::build). Auto takes Halves
/// from SolverOptions::cutFrom vertices, when the budget allows two partitions, and AMD below
/// (see computeOrdering for the measurements behind these choices).
enum class OrderingMethod { Auto, Amd, Halves };

/// How much of the machine a factorization and its solves may use, and the sizes from which
/// partitioning pays. The defaults were measured on 2 cores (see system.cpp).
struct SolverOptions {
  /// Thread budget: 0 takes the machine's cores (std::thread::hardware_concurrency). The mesh
  /// is cut into the largest power of two of partitions not above it (at most kMaxPartitions):
  /// 1 thread factors whole, 2 in halves.
  unsigned threads = 0;
  /// Vertices from which the Auto ordering partitions the mesh.
  std::size_t cutFrom = 40000;
  /// The largest separator (vertices of one node of the tree) a partitioned factor takes: its
  /// block of the factor is dense, O(s²) memory and O(s³) work.
  std::size_t maxSeparator = 3000;
  /// Free vertices of a leaf from which Auto factors it supernodally (simplicial below). Lower
  /// than for a whole factor (40k): a leaf's last block, its separators' Schur update, is
  /// dense, and BLAS pays off there. Measured on igea (2 cores, 4 and 8 partitions: leaves of
  /// 28k and 14k): cold factorization 1644 → 901 and 1388 → 961 ms.
  std::size_t leafSupernodalFrom = 10000;
  /// Free vertices from which Auto factors L_ff whole supernodally (simplicial below):
  /// measured on the bend benchmark (2 cores), simplicial factors 3–5× faster below.
  std::size_t simplicialBelow = 40000;
  /// Free vertices from which a whole factor's solve runs in two lanes (x and y, z) on the
  /// pool: on igea (111k unknowns, 2 cores) 34 → 28 ms; on indorelax (11k) the hand-over costs
  /// more than it saves.
  std::size_t splitSolveFrom = 40000;

  static constexpr unsigned kMaxPartitions = 64;
  /// The partition count the budget gives (a power of two, 1 to kMaxPartitions).
  unsigned partitions() const;
};

/// A fill-reducing ordering of the whole mesh's Laplacian, computed once per mesh (and choice
/// of weights): every System of the mesh restricts it to its free vertices instead of ordering
/// again, so a change of constraints pays only for the symbolic and numeric factorization.
struct Ordering {
  std::vector<std::int32_t> order;  // #V: the vertices in elimination order (empty: none)
  std::string method;               // "amd", "halves+amd", "partitioned-N+amd" or "none"
  double ms = 0;                    // time it took
  // Halves only (empty otherwise): the tree of the cut, with `partitions` (P, a power of two)
  // leaves. Per vertex, the leaf it is in (0 to P − 1) or the separator (P − 1 of them, one per
  // node of the tree) it belongs to: node h of the tree, numbered as a heap (the root 1, the
  // children of h 2h and 2h + 1, leaf i at P + i), is separator P + h − 1. For P = 2: 0 or 1 for
  // the half, 2 for the separator. `order` lists the leaves in turn, then the separators, deeper
  // nodes before shallower ones (P + P − 2 down to P).
  std::vector<std::uint8_t> part;
  std::uint32_t partitions = 1;
};

/// Orders L's pattern. Without CHOLMOD in the build it returns an empty ordering ("none") and
/// each System orders on its own.
/// `options` gives the partition count of a Halves ordering (at least 2 when Halves is asked
/// for) and the size from which Auto partitions.
std::shared_ptr<const Ordering> computeOrdering(const ArapModel& model,
                                                OrderingMethod method = OrderingMethod::Auto,
                                                const SolverOptions& options = {});

/// n_f by 3, one column per coordinate, rows in freeVertices() order: the layout the sparse
/// solver reads and writes without copies.
using FreeVectors = Eigen::Matrix<double, Eigen::Dynamic, 3>;

/// Where the non-zeros of a square sparse matrix fall, counted on a size × size grid
/// (row-major, row 0 at the top), for showing a sparsity pattern.
struct SparsityImage {
  int size = 0;
  std::vector<std::uint32_t> counts;  // size * size
};

class System {
 public:
  /// Builds L (from the model's weights), eliminates the constrained rows and columns, and
  /// factors L_ff, in the order `ordering` gives (computed here when null; its time then counts
  /// in factorizeMs(), and `options` its partition count). With a Halves ordering, the tree of
  /// its cut is used to as many partitions as the thread budget in `options` allows (and
  /// fewer where a leaf would keep less than its fair share of the free vertices or a separator
  /// is too large): the leaves are factored on the pool's threads and joined through their
  /// separators' dense Schur complements up the tree (solverName() then ends in "-halves" for
  /// two partitions, "-partitioned-N" for N). Refused, with a message naming the
  /// problem, when no vertex is free, when a connected component has free vertices but no
  /// constrained one, or when L_ff is not positive definite. Safe to call on a worker thread: it
  /// only reads the model.
  static Result<std::shared_ptr<const System>> build(const ArapModel& model,
                                                     std::span<const std::uint8_t> constrained,
                                                     SolverKind kind = SolverKind::Auto,
                                                     std::shared_ptr<const Ordering> ordering = {},
                                                     const SolverOptions& options = {});
  virtual ~System() = default;

  /// L_fc x_c, reading the targets x_c from the constrained rows of `positions` (#V by 3).
  /// Depends only on the targets: compute it again when they move, not every iteration.
  void constrainedTerm(const Positions& positions, FreeVectors& out) const;
  /// x = L_ff⁻¹ b. Reuses workspaces kept in the system, so one caller at a time: a system
  /// may be built on one thread and used on another, but not solved on two at once.
  virtual void solve(const FreeVectors& b, FreeVectors& x) const = 0;
  /// aᵀ L_ff b summed over the three coordinates (a, b: n_f by 3), in one pass over L_ff's
  /// lower triangle. The deformer uses it for the slope of the energy along a proposed step.
  double form(const FreeVectors& a, const FreeVectors& b) const;
  /// out = L_ff a (the L-BFGS direction's products), row by row on the local step's pool, from
  /// both triangles of L_ff, which the first call lays out (about 1.8× the lower triangle's
  /// memory).
  void multiply(const FreeVectors& a, FreeVectors& out) const;

  /// Convenience for one-off solves: `positions` (#V by 3) holds the targets in its
  /// constrained rows; overwrites its free rows with the solution for the local step's b.
  void solve(const Positions& rhs, Positions& positions) const;

  std::size_t freeCount() const { return freeVertices_.size(); }
  const std::vector<std::uint32_t>& freeVertices() const { return freeVertices_; }
  const std::vector<std::uint8_t>& constrainedMask() const { return constrained_; }
  const std::string& solverName() const { return solverName_; }
  /// Everything from the mask to a usable factor: assembly, ordering (when it was not given),
  /// symbolic analysis and numeric factorization.
  double factorizeMs() const { return factorizeMs_; }
  /// The ordering's share of factorizeMs() (0 when it was given), and its method.
  double orderingMs() const { return orderingMs_; }
  const std::string& orderingName() const { return orderingName_; }
  /// The partitions factored on their own (1: L_ff factored whole).
  std::size_t partitions() const { return partitions_; }
  /// Non-zeros of L_ff (lower triangle) and of its Cholesky factor.
  std::size_t matrixNonZeros() const { return matrixNonZeros_; }
  std::size_t factorNonZeros() const { return factorNonZeros_; }
  /// L_ff (lower triangle, free vertices in vertex order) and its Cholesky factor L (in the
  /// solver's fill-reducing order), binned on a grid of at most 128 × 128 cells. The factor's
  /// image is made on the first call (binning millions of non-zeros is not worth paying on
  /// every constraint change when nobody looks); any thread may ask.
  const SparsityImage& matrixPattern() const { return matrixPattern_; }
  const SparsityImage& factorPattern() const;

 protected:
  virtual SparsityImage factorImage() const = 0;

  struct Coupling {  // one entry of −L_fc: free row, constrained vertex, weight w
    std::uint32_t row, vertex;
    double weight;
  };

  std::vector<std::uint32_t> freeVertices_;  // free index → vertex
  std::vector<std::uint8_t> constrained_;    // #V
  std::vector<Coupling> coupling_;           // sorted by row
  // L_ff's lower triangle in compressed columns (column k: the diagonal, then rows > k).
  std::vector<std::int32_t> lowerStart_, lowerRows_;
  std::vector<double> lowerValues_;
  std::string solverName_;
  std::string orderingName_;
  double factorizeMs_ = 0;
  double orderingMs_ = 0;
  std::size_t matrixNonZeros_ = 0;
  std::size_t factorNonZeros_ = 0;
  std::size_t partitions_ = 1;
  SparsityImage matrixPattern_;

 private:
  mutable std::once_flag factorPatternOnce_;
  mutable SparsityImage factorPattern_;
  // L_ff in compressed rows, both triangles, for multiply().
  mutable std::once_flag rowsOnce_;
  mutable std::vector<std::int32_t> rowStart_, rowColumns_;
  mutable std::vector<double> rowValues_;
};

}  // namespace arap
