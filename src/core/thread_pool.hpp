// A fixed pool of worker threads for data-parallel loops:
// parallel_for(n, f) calls f(i) for every i in [0, n) and returns when all
// are done. Work is handed out dynamically in small chunks (an atomic
// counter), so uneven items (worlds with more obstacles in view) balance out.
// The calling thread works too, so a pool of size 1 runs inline. Between
// jobs, workers spin briefly before sleeping: back-to-back steps of a
// vectorized environment then start without a wake-up delay.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace coadm {

class ThreadPool {
 public:
  // num_threads counts the caller: 1 means no worker threads.
  explicit ThreadPool(int num_threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int size() const { return static_cast<int>(workers_.size()) + 1; }

  // f(begin, end) over chunks covering [0, n) exactly once. The first
  // exception thrown by any chunk is rethrown after all chunks finished.
  void parallel_for_chunks(size_t n, const std::function<void(size_t, size_t)>& f);

  template <typename F>
  void parallel_for(size_t n, F&& f) {
    parallel_for_chunks(n, [&f](size_t b, size_t e) {
      for (size_t i = b; i < e; ++i) f(i);
    });
  }

 private:
  void worker_loop();
  void run_chunks();

  std::vector<std::thread> workers_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::atomic<uint64_t> generation_{0};
  std::atomic<int> active_{0};       // workers still inside the current job
  std::atomic<size_t> next_{0};      // next unclaimed index
  std::atomic<bool> stop_{false};
  const std::function<void(size_t, size_t)>* job_ = nullptr;
  size_t job_n_ = 0, grain_ = 1;
  std::mutex error_mu_;
  std::exception_ptr error_;
};

}  // namespace coadm
