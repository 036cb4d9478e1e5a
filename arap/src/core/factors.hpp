#pragma once
// The parts behind System (arap/system.hpp), a file each:
//   lower_columns.cpp       L_ff as compressed lower columns; sparsity images
//   cholmod_support.cpp     CHOLMOD views of those arrays and its factorization to LLᵀ
//   cholmod_factor.cpp      L_ff factored whole by CHOLMOD (simplicial or supernodal)
//   partitioned_factor.cpp  L_ff cut into a tree of partitions, factored on the pool
//   eigen_factor.cpp        Eigen's SimplicialLDLT, for builds without CHOLMOD
//   ordering.cpp            fill-reducing orderings and the plane cut behind partitions
//   system.cpp              assembly of L_ff and L_fc, and the choice of factor
// Each factory below returns a System holding its factor, its solverName() and
// factorNonZeros() set; System::build fills in the rest (free vertices, coupling, timings).
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "arap/result.hpp"
#include "arap/system.hpp"

namespace arap::detail {

inline constexpr const char* kNotPositiveDefinite =
    "the system matrix L_ff is not positive definite; negative cotangent weights can cause "
    "this: try cotan_clamped";

// Bins (row, col) entries of an n × n matrix on a grid for System::matrixPattern(), through a
// table of each index's cell (a factor has millions of entries: two divisions each showed).
class PatternBinner {
 public:
  explicit PatternBinner(std::size_t n) {
    const std::size_t size = std::max<std::size_t>(n, 1);
    image_.size = static_cast<int>(std::min<std::size_t>(128, size));
    image_.counts.assign(static_cast<std::size_t>(image_.size) * image_.size, 0);
    cell_.resize(n);
    for (std::size_t i = 0; i < n; ++i)
      cell_[i] = static_cast<std::uint32_t>(i * static_cast<std::size_t>(image_.size) / size);
  }
  void add(std::size_t row, std::size_t col) {
    ++image_.counts[cell_[row] * static_cast<std::size_t>(image_.size) + cell_[col]];
  }
  SparsityImage take() { return std::move(image_); }

 private:
  std::vector<std::uint32_t> cell_;
  SparsityImage image_;
};

// The lower triangle of a symmetric matrix in compressed columns (the layout CHOLMOD reads):
// column k holds rows ≥ k, sorted, starting with the diagonal.
struct LowerColumns {
  std::size_t n = 0;
  std::vector<std::int32_t> start{0};  // n + 1
  std::vector<std::int32_t> rows;
  std::vector<double> values;  // empty for a pattern
  bool sorted = true;          // false: rows within a column in any order

  SparsityImage pattern() const {
    PatternBinner bin(n);
    for (std::size_t col = 0; col < n; ++col)
      for (auto k = start[col]; k < start[col + 1]; ++k)
        bin.add(static_cast<std::size_t>(rows[k]), col);
    return bin.take();
  }
};

// The principal submatrix of `a` on `selected` (indices of `a`), renumbered in that order:
// entry (r, c) of `a` with both selected lands at (max, min) of their new positions. Rows come
// out unsorted. `position` is scratch of a.n entries, all −1, and is left so.
LowerColumns principal(const LowerColumns& a, std::span<const std::int32_t> selected,
                       std::vector<std::int32_t>& position);

/// L's pattern over all vertices (lower triangle, unit values), for ordering.
LowerColumns fullLaplacianPattern(const Topology& t);

// The free indices of a partitioned factor, each list in elimination order: leaf i of the tree
// (P leaves) in leaves[i], the separator of heap node h (1 ≤ h < P) in separators[h].
struct FreeParts {
  std::vector<std::vector<std::int32_t>> leaves;      // P
  std::vector<std::vector<std::int32_t>> separators;  // P; [0] unused
  std::size_t count() const { return leaves.size(); }
};

/// The partitions of this free set (`order`: free indices in elimination order) with `count`
/// leaves, from a Halves ordering, or nothing where that cut does not serve it.
std::optional<FreeParts> freeParts(const Ordering& ordering, const std::vector<std::int32_t>& order,
                                   const std::vector<std::uint32_t>& freeVertices,
                                   std::size_t count, const SolverOptions& options);

/// L_ff factored whole by CHOLMOD, in `order` (free indices; empty: AMD). Solves of at least
/// `splitSolveFrom` unknowns run in two lanes.
Result<std::unique_ptr<System>> factorWhole(const LowerColumns& lff,
                                            std::vector<std::int32_t> order, bool supernodal,
                                            std::size_t splitSolveFrom);
/// L_ff factored in the partitions of `parts`; a null system where the cut does not serve
/// (a leaf's separator did not stay last in its factor), so that the caller tries fewer.
Result<std::unique_ptr<System>> factorPartitioned(const LowerColumns& lff, const FreeParts& parts,
                                                  SolverKind kind, std::size_t supernodalFrom);
/// L_ff factored by Eigen's SimplicialLDLT.
Result<std::unique_ptr<System>> factorWithEigen(const LowerColumns& lff);

}  // namespace arap::detail
