#pragma once
// A parallel loop over [0, n) for the local step, on a small pool of threads that sleep between
// loops. OpenMP's default is to spin after each loop, which on two cores steals the processor
// from the solver's BLAS threads (and from lavapipe's, in the editor) and made the whole step
// several times slower on a loaded machine; here chunks are handed out from an atomic counter,
// so a thread that was descheduled does not hold up the others.
#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

namespace arap::detail {

/// Lowers the calling thread's scheduling priority to `nice` (Linux: setpriority on the thread
/// id; elsewhere nothing happens). Returns whether it took effect.
bool lowerCurrentThreadPriority(int nice);
/// Lowers the priority of thread `id` (a kernel thread id) to `nice`.
bool lowerThreadPriority(long id, int nice);
/// The calling thread's kernel id (0 where there is none).
long currentThreadId();

class ThreadPool {
 public:
  /// `threads` workers besides the caller (0: hardware concurrency − 1).
  explicit ThreadPool(unsigned threads = 0);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  /// Calls body(begin, end, worker) over chunks of [0, n); worker < size(). Returns when done.
  /// Safe to call from several threads at once: the workers take one loop at a time, and a
  /// caller that finds them busy with another runs its own loop's chunks alone, in order, as
  /// worker 0 (each loop's worker indices are its own). So the editor's UI thread can run a
  /// loop while the solving session's thread runs one, and neither waits for the other. Not
  /// reentrant from inside a body.
  void forChunks(std::int64_t n, std::int64_t chunk,
                 const std::function<void(std::int64_t, std::int64_t, unsigned)>& body);
  /// Workers plus the calling thread.
  unsigned size() const { return static_cast<unsigned>(workers_.size()) + 1; }

  /// The process-wide pool of the local step.
  static ThreadPool& shared();

  /// Lowers the workers' scheduling priority to `nice` (Linux; elsewhere nothing happens). It
  /// cannot be raised again without privileges, so only a process that always wants its
  /// solver behind its other threads (the editor: behind the renderer) should call it.
  void lowerPriority(int nice);

 private:
  using Body = std::function<void(std::int64_t, std::int64_t, unsigned)>;
  // One loop. Workers hold it by shared_ptr, so one that wakes after the loop ended only finds
  // no chunk left (every chunk is claimed before the caller returns) and goes back to sleep:
  // the caller never waits for a thread that is not working.
  struct Loop {
    const Body* body = nullptr;
    std::int64_t n = 0, chunk = 1, chunks = 0;
    std::atomic<std::int64_t> next{0};
    std::atomic<std::int64_t> completed{0};
  };

  void work(unsigned worker);
  void runChunks(Loop& loop, unsigned worker);

  std::vector<std::thread> workers_;
  std::vector<long> workerIds_;     // kernel thread ids, for lowerPriority
  std::size_t startedWorkers_ = 0;  // workers that have written their id
  std::mutex mutex_;
  std::condition_variable wake_, done_, started_;
  std::shared_ptr<Loop> loop_;     // the current loop, null between loops
  std::atomic<bool> busy_{false};  // a caller's loop is on the workers
  std::uint64_t generation_ = 0;
  bool stop_ = false;
};

}  // namespace arap::detail
