#include "cholmod_support.hpp"

#ifdef ARAP_HAVE_CHOLMOD

namespace arap::detail {

// A CHOLMOD view of our arrays (no copy).
cholmod_sparse viewOf(const LowerColumns& a, bool patternOnly) {
  cholmod_sparse s{};
  s.nrow = s.ncol = a.n;
  s.nzmax = a.rows.size();
  s.p = const_cast<std::int32_t*>(a.start.data());
  s.i = const_cast<std::int32_t*>(a.rows.data());
  patternOnly = patternOnly || a.values.empty();
  s.x = patternOnly ? nullptr : const_cast<double*>(a.values.data());
  s.stype = -1;  // symmetric, lower triangle stored
  s.itype = CHOLMOD_INT;
  s.xtype = patternOnly ? CHOLMOD_PATTERN : CHOLMOD_REAL;
  s.dtype = CHOLMOD_DOUBLE;
  s.sorted = a.sorted ? 1 : 0;
  s.packed = 1;
  return s;
}

void startQuiet(cholmod_common& c) {
  cholmod_start(&c);
  c.print = 0;  // failures are reported through our own messages
  c.error_handler = nullptr;
}

SparsityImage patternOf(const cholmod_factor& f) {
  PatternBinner bin(f.n);
  if (f.is_super) {
    const auto* super = static_cast<const int*>(f.super);
    const auto* pi = static_cast<const int*>(f.pi);
    const auto* rows = static_cast<const int*>(f.s);
    for (std::size_t k = 0; k < f.nsuper; ++k)
      for (int col = super[k]; col < super[k + 1]; ++col)
        for (int r = pi[k]; r < pi[k + 1]; ++r)
          if (rows[r] >= col) bin.add(static_cast<std::size_t>(rows[r]), col);
  } else {
    const auto* p = static_cast<const int*>(f.p);
    const auto* rows = static_cast<const int*>(f.i);
    const auto* nz = static_cast<const int*>(f.nz);
    for (std::size_t col = 0; col < f.n; ++col)
      for (int r = p[col]; r < p[col] + nz[col]; ++r)
        bin.add(static_cast<std::size_t>(rows[r]), col);
  }
  return bin.take();
}

// Analyses and factors `a` in `order` (free positions in elimination order; empty: AMD) into
// an LLᵀ factor in simplicial, packed, monotonic form, even after a supernodal factorization:
// supernodal factors solve through BLAS calls on each supernode, which for three right-hand
// sides cost more than they save (measured on igea, 134k vertices: the simplicial solve of the
// same factor is about twice as fast), so the supernodal factorization's speed is kept and the
// factor converted once (an O(nnz) copy). `accept`, when given, judges the analysis's
// permutation before the numeric factorization: a null factor where it says no.
Result<cholmod_factor*> factorLower(const LowerColumns& a, std::vector<std::int32_t>& order,
                                    bool supernodal, cholmod_common& common,
                                    const std::function<bool(const int* perm)>& accept) {
  common.supernodal = supernodal ? CHOLMOD_SUPERNODAL : CHOLMOD_SIMPLICIAL;
  common.final_asis = 0;
  common.final_super = 0;
  common.final_ll = 1;
  common.final_pack = 1;
  common.final_monotonic = 1;
  common.nmethods = 1;
  common.method[0].ordering = order.empty() ? CHOLMOD_AMD : CHOLMOD_GIVEN;
  common.postorder = 1;
  cholmod_sparse view = viewOf(a, false);
  cholmod_factor* factor =
      cholmod_analyze_p(&view, order.empty() ? nullptr : order.data(), nullptr, 0, &common);
  if (!factor) return makeError("CHOLMOD could not analyse L_ff (out of memory?)");
  if (accept && !accept(static_cast<const int*>(factor->Perm))) {
    cholmod_free_factor(&factor, &common);
    return nullptr;
  }
  const int ok = cholmod_factorize(&view, factor, &common);
  if (!ok || common.status == CHOLMOD_NOT_POSDEF || factor->minor < factor->n || factor->is_super) {
    const bool notPositive = common.status == CHOLMOD_NOT_POSDEF || factor->minor < factor->n;
    cholmod_free_factor(&factor, &common);
    if (notPositive || !ok) return makeError(kNotPositiveDefinite);
    return makeError("CHOLMOD could not convert the factor (out of memory?)");
  }
  return factor;
}

}  // namespace arap::detail

#endif
