// The global step (Sorkine & Alexa 2007, eq. 9): L_ff p_f = b_f − L_fc x_c.
#include "arap/system.hpp"

#include <chrono>
#include <cstdio>
#include <mutex>
#include <string>
#include <type_traits>

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#ifdef ARAP_HAVE_CHOLMOD
#include <Eigen/CholmodSupport>
#endif

namespace arap {

namespace {

using SparseMatrix = Eigen::SparseMatrix<double>;

// Free vertices below which Auto takes CHOLMOD's simplicial factorization (see build()).
constexpr Eigen::Index kSimplicialBelow = 40000;

// Bins (row, col) entries of an n × n matrix on a grid for System::matrixPattern().
class PatternBinner {
 public:
  explicit PatternBinner(Eigen::Index n) : n_(std::max<Eigen::Index>(n, 1)) {
    image_.size = static_cast<int>(std::min<Eigen::Index>(128, n_));
    image_.counts.assign(static_cast<std::size_t>(image_.size) * image_.size, 0);
  }
  void add(Eigen::Index row, Eigen::Index col) {
    const auto r = static_cast<std::size_t>(row * image_.size / n_);
    const auto c = static_cast<std::size_t>(col * image_.size / n_);
    ++image_.counts[r * static_cast<std::size_t>(image_.size) + c];
  }
  SparsityImage take() { return std::move(image_); }

 private:
  Eigen::Index n_;
  SparsityImage image_;
};

SparsityImage patternOf(const SparseMatrix& m) {
  PatternBinner bin(m.rows());
  for (Eigen::Index col = 0; col < m.outerSize(); ++col)
    for (SparseMatrix::InnerIterator it(m, col); it; ++it) bin.add(it.row(), it.col());
  return bin.take();
}

#ifdef ARAP_HAVE_CHOLMOD
// Eigen keeps CHOLMOD's factor to itself; this exposes it to read the factor's pattern.
template <class Base>
struct ExposeFactor : Base {
  const cholmod_factor* factor() const { return this->m_cholmodFactor; }
};

SparsityImage patternOf(const cholmod_factor& f) {
  PatternBinner bin(static_cast<Eigen::Index>(f.n));
  if (f.is_super) {
    const auto* super = static_cast<const int*>(f.super);
    const auto* pi = static_cast<const int*>(f.pi);
    const auto* rows = static_cast<const int*>(f.s);
    for (std::size_t k = 0; k < f.nsuper; ++k)
      for (int col = super[k]; col < super[k + 1]; ++col)
        for (int r = pi[k]; r < pi[k + 1]; ++r)
          if (rows[r] >= col) bin.add(rows[r], col);
  } else {
    const auto* p = static_cast<const int*>(f.p);
    const auto* rows = static_cast<const int*>(f.i);
    const auto* nz = static_cast<const int*>(f.nz);
    for (std::size_t col = 0; col < f.n; ++col)
      for (int r = p[col]; r < p[col] + nz[col]; ++r)
        bin.add(rows[r], static_cast<Eigen::Index>(col));
  }
  return bin.take();
}
#endif

double msSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
      .count();
}

template <class Solver>
class FactoredSystem final : public System {
 public:
  FactoredSystem(std::vector<std::uint32_t> freeVertices, std::vector<std::uint8_t> constrained,
                 std::vector<std::int64_t> freeIndex, SparseMatrix lfc, std::string name)
      : freeIndex_(std::move(freeIndex)), lfc_(std::move(lfc)) {
    freeVertices_ = std::move(freeVertices);
    constrained_ = std::move(constrained);
    solverName_ = std::move(name);
  }

  Result<void> factor(const SparseMatrix& lff) {
    const auto start = std::chrono::steady_clock::now();
    solver_.analyzePattern(lff);
    if (solver_.info() == Eigen::Success) solver_.factorize(lff);
    if (solver_.info() != Eigen::Success)
      return makeError("the system matrix L_ff is not positive definite (" + solverName_ +
                       " failed); negative cotangent weights can cause this: try cotan_clamped");
    factorizeMs_ = msSince(start);
    matrixNonZeros_ = static_cast<std::size_t>(lff.nonZeros());
    matrixPattern_ = patternOf(lff);
    return {};
  }

  Solver& solver() { return solver_; }
  void setFactorNonZeros(std::size_t nnz) { factorNonZeros_ = nnz; }
  void setFactorPattern(SparsityImage image) { factorPattern_ = std::move(image); }

  void solve(const Positions& rhs, Positions& positions) const override {
    const auto nf = static_cast<Eigen::Index>(freeVertices_.size());
    // b_f − L_fc x_c: L_fc has columns only at constrained vertices, so the free rows of
    // `positions` (whatever they hold) do not contribute.
    Eigen::MatrixXd b = lfc_ * positions;
    for (Eigen::Index k = 0; k < nf; ++k) b.row(k) = rhs.row(freeVertices_[k]) - b.row(k);
    const Eigen::MatrixXd x = solver_.solve(b);
    for (Eigen::Index k = 0; k < nf; ++k) positions.row(freeVertices_[k]) = x.row(k);
  }

 private:
  std::vector<std::int64_t> freeIndex_;
  SparseMatrix lfc_;  // #free by #V
  Solver solver_;
};

std::string describeComponent(const Topology& t, std::uint32_t component) {
  std::size_t count = 0;
  std::uint32_t example = 0;
  for (std::uint32_t v = 0; v < t.component.size(); ++v)
    if (t.component[v] == component) {
      if (count == 0) example = v;
      ++count;
    }
  return "connected component " + std::to_string(component) + " (" + std::to_string(count) +
         " vertices, including vertex " + std::to_string(example) + ")";
}

#ifndef ARAP_HAVE_CHOLMOD
void logFallbackOnce() {
  static std::once_flag once;
  std::call_once(once, [] {
    std::fprintf(stderr, "solver: CHOLMOD is not in this build; using Eigen's SimplicialLDLT\n");
  });
}
#endif

}  // namespace

Result<std::shared_ptr<const System>> System::build(const ArapModel& model,
                                                    std::span<const std::uint8_t> constrained,
                                                    SolverKind kind) {
  const Topology& t = model.topology;
  const std::size_t n = t.vertexCount();
  if (constrained.size() != n)
    return makeError("constrained mask has " + std::to_string(constrained.size()) +
                     " entries for a mesh of " + std::to_string(n) + " vertices");

  // A vertex with no edge (unreferenced by any face) has nothing to solve for: it stays put.
  std::vector<std::uint8_t> mask(constrained.begin(), constrained.end());
  for (std::uint32_t v = 0; v < n; ++v)
    if (t.degree(v) == 0) mask[v] = 1;

  std::vector<std::uint32_t> freeVertices;
  std::vector<std::int64_t> freeIndex(n, -1);
  for (std::uint32_t v = 0; v < n; ++v)
    if (!mask[v]) {
      freeIndex[v] = static_cast<std::int64_t>(freeVertices.size());
      freeVertices.push_back(v);
    }
  if (freeVertices.empty()) return makeError("no free vertex: every vertex is constrained");

  std::vector<std::uint8_t> anchored(t.componentCount, 0), hasFree(t.componentCount, 0);
  for (std::uint32_t v = 0; v < n; ++v) (mask[v] ? anchored : hasFree)[t.component[v]] = 1;
  for (std::uint32_t c = 0; c < t.componentCount; ++c)
    if (hasFree[c] && !anchored[c])
      return makeError(describeComponent(t, c) +
                       " has no fixed or handle vertex, so its position is undetermined");

  const auto nf = static_cast<Eigen::Index>(freeVertices.size());
  std::vector<Eigen::Triplet<double>> ff, fc;
  ff.reserve(t.neighbors.size() / 2 + freeVertices.size());
  for (Eigen::Index k = 0; k < nf; ++k) {
    const std::uint32_t i = freeVertices[k];
    double diagonal = 0;
    for (std::uint32_t e = t.offsets[i]; e < t.offsets[i + 1]; ++e) {
      const std::uint32_t j = t.neighbors[e];
      const double w = model.edgeWeights[e];
      diagonal += w;
      if (mask[j])
        fc.emplace_back(k, j, -w);
      else if (freeIndex[j] < k)
        ff.emplace_back(k, freeIndex[j], -w);  // lower triangle
    }
    ff.emplace_back(k, k, diagonal);
  }
  SparseMatrix lff(nf, nf), lfc(nf, static_cast<Eigen::Index>(n));
  lff.setFromTriplets(ff.begin(), ff.end());
  lfc.setFromTriplets(fc.begin(), fc.end());

  auto finish = [&](auto system) -> Result<std::shared_ptr<const System>> {
    if (auto r = system->factor(lff); !r) return r.error();
    return std::shared_ptr<const System>(std::move(system));
  };
#ifdef ARAP_HAVE_CHOLMOD
  if (kind != SolverKind::Eigen) {
    // Measured on the bend benchmark (2 cores): below some 40k unknowns CHOLMOD's simplicial
    // LLᵀ factors 3–5× faster than its supernodal one and solves faster too (supernodes of a
    // surface Laplacian that small are too thin for BLAS to pay off); above, supernodal wins
    // the factorization.
    const bool simplicial = kind == SolverKind::CholmodSimplicial ||
                            (kind == SolverKind::Auto && nf < kSimplicialBelow);
    auto build = [&](auto tag, const char* name) -> Result<std::shared_ptr<const System>> {
      using Solver = typename decltype(tag)::type;
      auto system = std::make_shared<FactoredSystem<Solver>>(
          std::move(freeVertices), std::move(mask), std::move(freeIndex), std::move(lfc), name);
      auto result = finish(system);
      if (result.ok()) {
        system->setFactorNonZeros(static_cast<std::size_t>(system->solver().cholmod().lnz));
        system->setFactorPattern(patternOf(*system->solver().factor()));
      }
      return result;
    };
    if (simplicial)
      return build(std::type_identity<
                       ExposeFactor<Eigen::CholmodSimplicialLLT<SparseMatrix, Eigen::Lower>>>{},
                   "cholmod-simplicial");
    return build(
        std::type_identity<ExposeFactor<Eigen::CholmodSupernodalLLT<SparseMatrix, Eigen::Lower>>>{},
        "cholmod-supernodal");
  }
#else
  if (kind == SolverKind::Cholmod || kind == SolverKind::CholmodSimplicial)
    return makeError("this build has no CHOLMOD");
  if (kind == SolverKind::Auto) logFallbackOnce();
#endif
  using Ldlt = Eigen::SimplicialLDLT<SparseMatrix, Eigen::Lower>;
  auto system = std::make_shared<FactoredSystem<Ldlt>>(std::move(freeVertices), std::move(mask),
                                                       std::move(freeIndex), std::move(lfc),
                                                       "eigen-simplicial-ldlt");
  auto result = finish(system);
  if (result.ok()) {
    const SparseMatrix factorL = system->solver().matrixL();
    system->setFactorNonZeros(static_cast<std::size_t>(factorL.nonZeros()));
    system->setFactorPattern(patternOf(factorL));
    // LDLᵀ succeeds on indefinite matrices: require a positive D, as Cholesky would.
    if ((system->solver().vectorD().array() <= 0).any())
      return makeError(
          "the system matrix L_ff is not positive definite; negative cotangent "
          "weights can cause this: try cotan_clamped");
  }
  return result;
}

}  // namespace arap
