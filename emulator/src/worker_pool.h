// A small persistent pool for per-frame parallel loops: creating threads per frame (1 kHz) would
// cost more than the work. Private to the emulator.
#pragma once

#include <atomic>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace evtraj::emulator {

class WorkerPool {
 public:
  // `threads` workers in all, the calling thread included (1 = run inline, no threads).
  explicit WorkerPool(int threads);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  // Calls task(i) for i in [0, count), spread over the workers; returns when all are done.
  // Tasks are handed out dynamically, so which thread runs task i is not fixed: results must
  // depend only on i.
  void Run(int count, const std::function<void(int)>& task);

  int threads() const { return static_cast<int>(workers_.size()) + 1; }

 private:
  void WorkerLoop();
  void Drain();

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable start_;
  std::condition_variable done_;
  const std::function<void(int)>* task_ = nullptr;
  int count_ = 0;
  std::atomic<int> next_{0};
  int busy_ = 0;
  uint64_t generation_ = 0;
  bool stop_ = false;
};

}  // namespace evtraj::emulator
