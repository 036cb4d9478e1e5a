#pragma once
// The threading settings CHOLMOD's factorizations want, set around the library's own calls and
// put back afterwards, so a program that links arap keeps its own OpenMP and OpenBLAS settings.
//
// Why they are wanted: Debian's CHOLMOD opens an OpenMP parallel region (with a fixed thread
// count, so OMP_NUM_THREADS does not reach it) around small scatter loops of every supernode of
// a supernodal factorization; on igea (134k vertices, 12k supernodes) the wake-ups and futex
// calls of those regions cost a fifth of the factorization (750 → 595 ms on 2 cores with them
// serialized). Its BLAS, OpenBLAS's pthread build, hands large calls to threads that spin
// (sched_yield) between calls: a whole factorization of igea is no faster with them (430–506
// against 433–489 ms with one BLAS thread), and beside the two halves of a factorization in
// halves they took the halves from 283–403 to 600–750 ms. So while a factorization runs, OpenMP
// regions are inactive and BLAS runs on the calling thread.
//
// Whose settings they are: OpenMP's max-active-levels is a per-thread setting (OpenMP 5: one
// copy per data environment; libgomp and LLVM's runtime keep it per thread, and a thread the
// runtime did not create starts from the default), so it is set and restored on each thread
// that calls CHOLMOD, a pool worker included. OpenBLAS's thread count is one for the process,
// so the first scope in the process to open saves it and the last to close restores it: two
// factorizations on two threads at once then restore the value from before either began.
// While a scope is open, OpenBLAS calls from elsewhere in the process run on one thread too.
//
// The entry points are looked up at run time in the runtimes CHOLMOD loaded; a CHOLMOD without
// OpenMP, or another BLAS, lacks them and nothing is changed.
namespace arap::detail {

class CholmodThreadScope {
 public:
  CholmodThreadScope();
  ~CholmodThreadScope();
  CholmodThreadScope(const CholmodThreadScope&) = delete;
  CholmodThreadScope& operator=(const CholmodThreadScope&) = delete;
};

}  // namespace arap::detail
