#include "parallel.hpp"

namespace arap::detail {

ThreadPool::ThreadPool(unsigned threads) {
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency()) - 1;
  for (unsigned w = 0; w < threads; ++w) workers_.emplace_back([this, w] { work(w + 1); });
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
