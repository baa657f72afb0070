// A fixed pool of worker threads running index ranges: parallel_for(n, f)
// calls f(i) for i in [0, n), split into contiguous chunks, one per thread,
// and returns when all are done. The calling thread takes a chunk too, so a
// pool of size 1 runs everything inline with no synchronization.
#pragma once

#include <condition_variable>
#include <cstddef>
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

  // f(begin, end) over contiguous chunks of [0, n). Exceptions from any chunk
  // are rethrown (the first one) after all chunks finished.
  void parallel_for_chunks(size_t n, const std::function<void(size_t, size_t)>& f);

  template <typename F>
  void parallel_for(size_t n, F&& f) {
    parallel_for_chunks(n, [&f](size_t b, size_t e) {
      for (size_t i = b; i < e; ++i) f(i);
    });
  }

 private:
  void worker_loop(int worker_index);

  std::vector<std::thread> workers_;
  std::mutex mu_;
  std::condition_variable cv_start_, cv_done_;
  const std::function<void(size_t, size_t)>* job_ = nullptr;
  size_t job_n_ = 0;
  uint64_t generation_ = 0;
  int pending_ = 0;
  bool stop_ = false;
  std::exception_ptr error_;
};

}  // namespace coadm
