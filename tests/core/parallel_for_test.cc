#include "evtraj/core/util/parallel_for.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "evtraj/core/util/error.h"

namespace evtraj {
namespace {

TEST(ParallelFor, RunsEveryIndexExactlyOnce) {
  for (int threads : {1, 2, 3, 8}) {
    for (int64_t n : {1, 2, 7, 1000}) {
      std::vector<std::atomic<int>> calls(n);
      ParallelFor(n, threads, [&](int64_t i) { calls[i].fetch_add(1); });
      for (int64_t i = 0; i < n; ++i)
        ASSERT_EQ(calls[i].load(), 1) << threads << " " << n << " " << i;
    }
  }
}

TEST(ParallelFor, ZeroIndicesCallsNothing) {
  int calls = 0;
  ParallelFor(0, 4, [&](int64_t) { ++calls; });
  ThreadPool pool(3);
  pool.ParallelFor(0, [&](int64_t) { ++calls; });
  EXPECT_EQ(calls, 0);
}

TEST(ParallelFor, MoreThreadsThanIndicesUsesWorkersBelowN) {
  std::vector<std::atomic<int>> calls(3);
  std::atomic<int> max_worker{0};
  ParallelFor(3, 16, [&](int64_t i, int worker) {
    calls[i].fetch_add(1);
    int seen = max_worker.load();
    while (worker > seen && !max_worker.compare_exchange_weak(seen, worker)) {
    }
  });
  for (auto& c : calls) EXPECT_EQ(c.load(), 1);
  EXPECT_LT(max_worker.load(), 3);
}

TEST(ParallelFor, WorkerIndexIsInRangeAndOneThreadPerWorker) {
  ThreadPool pool(4);
  std::vector<std::thread::id> owner(4);
  std::mutex mutex;
  bool consistent = true;
  pool.ParallelFor(200, [&](int64_t, int worker) {
    ASSERT_GE(worker, 0);
    ASSERT_LT(worker, 4);
    std::lock_guard lock(mutex);
    if (owner[worker] == std::thread::id()) owner[worker] = std::this_thread::get_id();
    consistent &= owner[worker] == std::this_thread::get_id();
  });
  EXPECT_TRUE(consistent);
  // the calling thread is worker 0 whenever it ran an index
  EXPECT_TRUE(owner[0] == std::thread::id() || owner[0] == std::this_thread::get_id());
}

TEST(ParallelFor, RethrowsTheExceptionOfTheLowestFailingIndex) {
  for (int threads : {1, 2, 4, 8}) {
    for (int repeat = 0; repeat < 20; ++repeat) {
      try {
        ParallelFor(100, threads, [&](int64_t i) {
          // the higher failing indices fail at once, the lowest one late
          if (i == 17) {
            std::this_thread::sleep_for(std::chrono::milliseconds(2));
            throw std::runtime_error("index 17");
          }
          if (i == 18 || i == 19 || i == 40) throw Error("index " + std::to_string(i));
        });
        FAIL() << "no exception";
      } catch (const std::runtime_error& e) {
        EXPECT_STREQ(e.what(), "index 17") << threads;
      }
    }
  }
}

TEST(ParallelFor, StopsHandingOutIndicesAfterAFailure) {
  std::atomic<int64_t> ran{0};
  EXPECT_THROW(ParallelFor(100000, 4,
                           [&](int64_t i) {
                             ran.fetch_add(1);
                             if (i == 10) throw Error("stop");
                             // Without the pause the other workers could run all the
                             // indices while the failing one is descheduled (2 cores).
                             std::this_thread::sleep_for(std::chrono::microseconds(100));
                           }),
               Error);
  // indices below the failing one all run; far fewer than all of them do
  EXPECT_GE(ran.load(), 11);
  EXPECT_LT(ran.load(), 100000);
}

TEST(ParallelFor, NonStandardExceptionsAreRethrownToo) {
  EXPECT_THROW(ParallelFor(10, 3,
                           [](int64_t i) {
                             if (i == 5) throw 42;
                           }),
               int);
}

TEST(ThreadPool, ReusableAfterAFailureAndAcrossManyCalls) {
  ThreadPool pool(3);
  EXPECT_EQ(pool.threads(), 3);
  EXPECT_THROW(pool.ParallelFor(50,
                                [](int64_t i) {
                                  if (i % 7 == 3) throw Error("fail");
                                }),
               Error);
  for (int call = 0; call < 2000; ++call) {
    const int64_t n = call % 5;
    std::vector<std::atomic<int>> calls(n);
    pool.ParallelFor(n, [&](int64_t i) { calls[i].fetch_add(1); });
    for (auto& c : calls) ASSERT_EQ(c.load(), 1) << call;
  }
}

TEST(ParallelFor, RejectsBadArguments) {
  EXPECT_THROW(ParallelFor(-1, 2, [](int64_t) {}), Error);
  EXPECT_THROW(ParallelFor(5, 0, [](int64_t) {}), Error);
  EXPECT_THROW(ThreadPool(0), Error);
}

}  // namespace
}  // namespace evtraj
