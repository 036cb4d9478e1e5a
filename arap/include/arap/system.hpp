#pragma once
// The global step for one constrained set: L_ff p_f = b_f − L_fc x_c, factored once.
#include <cstdint>
#include <memory>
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

/// Where the non-zeros of a square sparse matrix fall, counted on a size × size grid
/// (row-major, row 0 at the top), for showing a sparsity pattern.
struct SparsityImage {
  int size = 0;
  std::vector<std::uint32_t> counts;  // size * size
};

class System {
 public:
  /// Builds L (from the model's weights), eliminates the constrained rows and columns, and
  /// factors L_ff. Refused, with a message naming the problem, when no vertex is free, when a
  /// connected component has free vertices but no constrained one, or when L_ff is not positive
  /// definite. Safe to call on a worker thread: it only reads the model.
  static Result<std::shared_ptr<const System>> build(const ArapModel& model,
                                                     std::span<const std::uint8_t> constrained,
                                                     SolverKind kind = SolverKind::Auto);
  virtual ~System() = default;

  /// `positions` (#V by 3) holds the targets in its constrained rows; overwrites its free rows
  /// with the solution for the right-hand side `rhs` (#V by 3, the local step's b).
  virtual void solve(const Positions& rhs, Positions& positions) const = 0;

  std::size_t freeCount() const { return freeVertices_.size(); }
  const std::vector<std::uint32_t>& freeVertices() const { return freeVertices_; }
  const std::vector<std::uint8_t>& constrainedMask() const { return constrained_; }
  const std::string& solverName() const { return solverName_; }
  double factorizeMs() const { return factorizeMs_; }
  /// Non-zeros of L_ff (lower triangle) and of its Cholesky factor.
  std::size_t matrixNonZeros() const { return matrixNonZeros_; }
  std::size_t factorNonZeros() const { return factorNonZeros_; }
  /// L_ff (lower triangle, free vertices in vertex order) and its Cholesky factor L (in the
  /// solver's fill-reducing order), binned on a grid of at most 128 × 128 cells.
  const SparsityImage& matrixPattern() const { return matrixPattern_; }
  const SparsityImage& factorPattern() const { return factorPattern_; }

 protected:
  std::vector<std::uint32_t> freeVertices_;  // free index → vertex
  std::vector<std::uint8_t> constrained_;    // #V
  std::string solverName_;
  double factorizeMs_ = 0;
  std::size_t matrixNonZeros_ = 0;
  std::size_t factorNonZeros_ = 0;
  SparsityImage matrixPattern_;
  SparsityImage factorPattern_;
};

}  // namespace arap
