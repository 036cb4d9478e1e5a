#include "parallel.hpp"

#ifdef __linux__
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>
#endif

namespace arap::detail {

long currentThreadId() {
#ifdef __linux__
  return static_cast<long>(syscall(SYS_gettid));
#else
  return 0;
#endif
}

bool lowerThreadPriority(long id, int nice) {
#ifdef __linux__
  // On Linux a nice value belongs to a thread, not to the whole process.
  return id > 0 && setpriority(PRIO_PROCESS, static_cast<id_t>(id), nice) == 0;
#else
  (void)id;
  (void)nice;
  return false;
#endif
}

bool lowerCurrentThreadPriority(int nice) {
  return lowerThreadPriority(currentThreadId(), nice);
}

ThreadPool::ThreadPool(unsigned threads) {
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency()) - 1;
  workerIds_.assign(threads, 0);
  for (unsigned w = 0; w < threads; ++w) workers_.emplace_back([this, w] { work(w + 1); });
}

void ThreadPool::lowerPriority(int nice) {
  std::unique_lock lock(mutex_);
  // Wait for every worker to have said who it is (they do so first thing).
  started_.wait(lock, [&] { return startedWorkers_ == workerIds_.size(); });
  for (long id : workerIds_) lowerThreadPriority(id, nice);
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  for (auto& t : workers_) t.join();
}

ThreadPool& ThreadPool::shared() {
  static ThreadPool pool;
  return pool;
}

void ThreadPool::runChunks(Loop& loop, unsigned worker) {
  for (;;) {
    const std::int64_t begin = loop.next.fetch_add(loop.chunk, std::memory_order_relaxed);
    if (begin >= loop.n) return;
    (*loop.body)(begin, std::min(loop.n, begin + loop.chunk), worker);
    if (loop.completed.fetch_add(1, std::memory_order_acq_rel) + 1 == loop.chunks) {
      std::lock_guard lock(mutex_);
      done_.notify_all();
    }
  }
}

void ThreadPool::work(unsigned worker) {
  {
    std::lock_guard lock(mutex_);
    workerIds_[worker - 1] = currentThreadId();
    ++startedWorkers_;
  }
  started_.notify_all();
  std::uint64_t seen = 0;
  for (;;) {
    std::shared_ptr<Loop> loop;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return stop_ || (loop_ && generation_ != seen); });
      if (stop_) return;
      seen = generation_;
      loop = loop_;
    }
    runChunks(*loop, worker);
  }
}

void ThreadPool::forChunks(std::int64_t n, std::int64_t chunk, const Body& body) {
  if (n <= 0) return;
  chunk = std::max<std::int64_t>(1, chunk);
  if (workers_.empty() || n <= chunk) {
    body(0, n, 0);
    return;
  }
  // The workers serve one loop at a time. A caller that finds them taken by another caller's
  // loop runs its chunks alone, at its own thread's priority, rather than wait for that loop or
  // share the workers with it.
  if (busy_.exchange(true, std::memory_order_acquire)) {
    for (std::int64_t begin = 0; begin < n; begin += chunk)
      body(begin, std::min(n, begin + chunk), 0);
    return;
  }
  struct Release {
    std::atomic<bool>& busy;
    ~Release() { busy.store(false, std::memory_order_release); }
  } release{busy_};
  auto loop = std::make_shared<Loop>();
  loop->body = &body;
  loop->n = n;
  loop->chunk = chunk;
  loop->chunks = (n + chunk - 1) / chunk;
  {
    std::lock_guard lock(mutex_);
    loop_ = loop;
    ++generation_;
  }
  wake_.notify_all();
  runChunks(*loop, 0);
  std::unique_lock lock(mutex_);
  done_.wait(lock, [&] { return loop->completed.load(std::memory_order_acquire) == loop->chunks; });
  loop_.reset();
}

}  // namespace arap::detail
