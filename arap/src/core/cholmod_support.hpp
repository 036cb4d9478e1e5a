#pragma once
// CHOLMOD over our arrays: views without copies, a quiet start, and the factorization every
// CHOLMOD-based factor uses.
#ifdef ARAP_HAVE_CHOLMOD
#include <cstdint>
#include <functional>
#include <vector>

#include <cholmod.h>

#include "factors.hpp"

namespace arap::detail {

// A CHOLMOD view of our arrays (no copy).
cholmod_sparse viewOf(const LowerColumns& a, bool patternOnly);
/// cholmod_start without its printing: failures come back through our own messages.
void startQuiet(cholmod_common& c);
/// The factor's non-zeros binned for System::factorPattern().
SparsityImage patternOf(const cholmod_factor& f);
// Analyses and factors `a` in `order` (free positions in elimination order; empty: AMD) into
// an LLᵀ factor in simplicial, packed, monotonic form, even after a supernodal factorization:
// supernodal factors solve through BLAS calls on each supernode, which for three right-hand
// sides cost more than they save (measured on igea, 134k vertices: the simplicial solve of the
// same factor is about twice as fast), so the supernodal factorization's speed is kept and the
// factor converted once (an O(nnz) copy).
/// Analyses and factors `a` in `order` (empty: AMD) into a simplicial LLᵀ factor; with
/// `accept`, a null factor where it refuses the analysis's permutation (nothing factored).
Result<cholmod_factor*> factorLower(const LowerColumns& a, std::vector<std::int32_t>& order,
                                    bool supernodal, cholmod_common& common,
                                    const std::function<bool(const int* perm)>& accept = {});

// A simplicial CHOLMOD factor's columns: column j holds nz[j] entries from p[j], the diagonal
// first, each a row index and a value.
struct FactorColumns {
  int* p;
  int* rows;
  int* nz;
  double* values;
  explicit FactorColumns(const cholmod_factor& f)
      : p(static_cast<int*>(f.p)),
        rows(static_cast<int*>(f.i)),
        nz(static_cast<int*>(f.nz)),
        values(static_cast<double*>(f.x)) {}
};

}  // namespace arap::detail
#endif
