// L_ff factored whole by CHOLMOD.
//
// CHOLMOD is called directly rather than through Eigen's wrapper, which allocates and copies
// the right-hand side and the solution on every solve: here L_ff is assembled straight into
// CHOLMOD's compressed-column form, the fill-reducing ordering comes from the mesh (computed
// once, see computeOrdering) and cholmod_solve2 reuses its workspaces, so a solve allocates
// nothing.
#include "cholmod_support.hpp"

#ifdef ARAP_HAVE_CHOLMOD

#include <array>
#include <cassert>
#include <cstring>

#include "parallel.hpp"

namespace arap::detail {

namespace {

class CholmodSystem final : public System {
 public:
  explicit CholmodSystem(std::size_t splitSolveFrom) : splitSolveFrom_(splitSolveFrom) {
    for (Lane& lane : lanes_) startQuiet(lane.common);
  }
  ~CholmodSystem() override {
    for (Lane& lane : lanes_) {
      cholmod_free_dense(&lane.x, &lane.common);
      cholmod_free_dense(&lane.y, &lane.common);
      cholmod_free_dense(&lane.e, &lane.common);
    }
    cholmod_free_factor(&factor_, &common_);
    for (Lane& lane : lanes_) cholmod_finish(&lane.common);
  }
  CholmodSystem(const CholmodSystem&) = delete;
  CholmodSystem& operator=(const CholmodSystem&) = delete;

  /// `order`: free indices in elimination order, or empty to let CHOLMOD order (AMD).
  Result<void> factor(const LowerColumns& a, std::vector<std::int32_t> order, bool supernodal) {
    auto factor = factorLower(a, order, supernodal, common_);
    if (!factor) return factor.error();
    factor_ = *factor;
    factorNonZeros_ = static_cast<std::size_t>(common_.lnz);
    solverName_ = supernodal ? "cholmod-supernodal" : "cholmod-simplicial";
    return {};
  }

  void solve(const FreeVectors& b, FreeVectors& x) const override {
    assert(static_cast<std::size_t>(b.rows()) == freeCount());
    x.resize(b.rows(), 3);
    // A triangular solve is bound by the latency of walking the factor more than by reading
    // it: on igea (111k unknowns, 5.8M non-zeros, 2 cores) one column takes 24.5 ms and all
    // three 34 ms. Two lanes, x and y in one and z in the other, run by the caller and the
    // pool's worker (the caller takes both when the worker is busy), take 28 ms there; on
    // indorelax (11k unknowns) the hand-over costs more than it saves (1.45 → 1.6–2.0 ms).
    if (freeCount() >= splitSolveFrom_ && detail::ThreadPool::shared().size() > 1) {
      detail::ThreadPool::shared().forChunks(2, 1, [&](std::int64_t lane, std::int64_t, unsigned) {
        solveColumns(lanes_[static_cast<std::size_t>(lane)], b, x, lane == 0 ? 0 : 2,
                     lane == 0 ? 2 : 1);
      });
    } else {
      solveColumns(lanes_[0], b, x, 0, 3);
    }
  }

  SparsityImage factorImage() const override { return patternOf(*factor_); }

 private:
  // One CHOLMOD common block and solve2's workspaces per lane of a solve: CHOLMOD keeps
  // status and workspace in its common block, so even a solve writes to it. The factor itself
  // is only read by a solve and is shared. The factorization uses lane 0's.
  struct Lane {
    cholmod_common common{};
    cholmod_dense *x = nullptr, *y = nullptr, *e = nullptr;
  };

  void solveColumns(Lane& lane, const FreeVectors& b, FreeVectors& x, std::size_t first,
                    std::size_t count) const {
    const std::size_t n = freeCount();
    cholmod_dense rhs{};
    rhs.nrow = rhs.d = n;
    rhs.ncol = count;
    rhs.nzmax = count * n;
    rhs.x = const_cast<double*>(b.data() + first * n);  // column-major: columns are contiguous
    rhs.xtype = CHOLMOD_REAL;
    rhs.dtype = CHOLMOD_DOUBLE;
    cholmod_solve2(CHOLMOD_A, factor_, &rhs, nullptr, &lane.x, nullptr, &lane.y, &lane.e,
                   &lane.common);
    std::memcpy(x.data() + first * n, lane.x->x, sizeof(double) * count * n);
  }

  std::size_t splitSolveFrom_;
  mutable std::array<Lane, 2> lanes_;
  cholmod_common& common_ = lanes_[0].common;
  cholmod_factor* factor_ = nullptr;
};

}  // namespace

Result<std::unique_ptr<System>> factorWhole(const LowerColumns& lff,
                                            std::vector<std::int32_t> order, bool supernodal,
                                            std::size_t splitSolveFrom) {
  auto system = std::make_unique<CholmodSystem>(splitSolveFrom);
  if (auto r = system->factor(lff, std::move(order), supernodal); !r) return r.error();
  return std::unique_ptr<System>(std::move(system));
}

}  // namespace arap::detail

#endif
