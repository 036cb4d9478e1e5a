// Eigen's SimplicialLDLT: the factor of builds without CHOLMOD (and SolverKind::Eigen).
#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>

#include "factors.hpp"

namespace arap::detail {

namespace {

using SparseMatrix = Eigen::SparseMatrix<double>;

class EigenSystem final : public System {
 public:
  Result<void> factor(const LowerColumns& a) {
    const auto n = static_cast<Eigen::Index>(a.n);
    const Eigen::Map<const SparseMatrix> lower(n, n, static_cast<Eigen::Index>(a.rows.size()),
                                               a.start.data(), a.rows.data(), a.values.data());
    solver_.compute(lower);
    // LDLᵀ succeeds on indefinite matrices: require a positive D, as Cholesky would.
    if (solver_.info() != Eigen::Success || (solver_.vectorD().array() <= 0).any())
      return makeError(kNotPositiveDefinite);
    factorNonZeros_ = static_cast<std::size_t>(SparseMatrix(solver_.matrixL()).nonZeros());
    solverName_ = "eigen-simplicial-ldlt";
    return {};
  }
  void solve(const FreeVectors& b, FreeVectors& x) const override { x = solver_.solve(b); }
  SparsityImage factorImage() const override {
    const SparseMatrix l = solver_.matrixL();
    PatternBinner bin(static_cast<std::size_t>(l.rows()));
    for (Eigen::Index col = 0; col < l.outerSize(); ++col)
      for (SparseMatrix::InnerIterator it(l, col); it; ++it)
        bin.add(static_cast<std::size_t>(it.row()), static_cast<std::size_t>(it.col()));
    return bin.take();
  }

 private:
  Eigen::SimplicialLDLT<SparseMatrix, Eigen::Lower> solver_;
};

}  // namespace

Result<std::unique_ptr<System>> factorWithEigen(const LowerColumns& lff) {
  auto system = std::make_unique<EigenSystem>();
  if (auto r = system->factor(lff); !r) return r.error();
  return std::unique_ptr<System>(std::move(system));
}

}  // namespace arap::detail
