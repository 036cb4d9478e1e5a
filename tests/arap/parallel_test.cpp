// The thread pool taken by two callers at once, as the editor's UI thread (the distortion map's
// fit) and the solving session's thread take the shared one: every loop runs each of its chunks
// exactly once, and within a loop no worker index is used by two threads at a time.
#include <atomic>
#include <cstdint>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "../../arap/src/core/parallel.hpp"

namespace {

TEST(ThreadPool, LoopsFromTwoThreadsAtOnceEachRunEveryChunkOnce) {
  arap::detail::ThreadPool pool(3);
  constexpr int kLoops = 400;
  constexpr std::int64_t kN = 97;
  std::atomic<int> missedOrRepeated{0}, sharedWorker{0}, badWorker{0};
  const auto caller = [&] {
    for (int loop = 0; loop < kLoops; ++loop) {
      std::vector<std::atomic<int>> visits(kN);
      std::vector<std::atomic<int>> inUse(pool.size());
      pool.forChunks(kN, 4, [&](std::int64_t begin, std::int64_t end, unsigned worker) {
        if (worker >= pool.size()) {
          ++badWorker;
          return;
        }
        if (inUse[worker].fetch_add(1) != 0) ++sharedWorker;
        for (std::int64_t i = begin; i < end; ++i) visits[static_cast<std::size_t>(i)]++;
        inUse[worker].fetch_sub(1);
      });
      for (const auto& v : visits)
        if (v.load() != 1) ++missedOrRepeated;
    }
  };
  std::thread a(caller), b(caller);
  a.join();
  b.join();
  EXPECT_EQ(missedOrRepeated.load(), 0);
  EXPECT_EQ(sharedWorker.load(), 0);
  EXPECT_EQ(badWorker.load(), 0);
}

// A loop that finds the workers busy runs alone, chunk by chunk in order, on its own thread.
TEST(ThreadPool, ALoopThatFindsTheWorkersBusyRunsOnItsCallerInOrder) {
  arap::detail::ThreadPool pool(1);
  std::atomic<bool> holding{false}, release{false};
  std::thread holder([&] {
    pool.forChunks(2, 1, [&](std::int64_t, std::int64_t, unsigned) {
      holding = true;
      while (!release) std::this_thread::yield();
    });
  });
  while (!holding) std::this_thread::yield();
  // The holder's loop has both chunks claimed (one per thread) or one running and one queued;
  // either way it is on the workers until released.
  const auto me = std::this_thread::get_id();
  std::vector<std::int64_t> begins;
  bool elsewhere = false;
  pool.forChunks(10, 3, [&](std::int64_t begin, std::int64_t, unsigned worker) {
    begins.push_back(begin);  // only this thread touches it when the loop runs alone
    elsewhere = elsewhere || std::this_thread::get_id() != me || worker != 0;
  });
  release = true;
  holder.join();
  EXPECT_FALSE(elsewhere);
  EXPECT_EQ(begins, (std::vector<std::int64_t>{0, 3, 6, 9}));
}

}  // namespace
