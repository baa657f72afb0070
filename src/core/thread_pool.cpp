#include "core/thread_pool.hpp"

#include <algorithm>
#include <chrono>

namespace coadm {

namespace {
// Spin this long for the next job before sleeping on the condition variable.
constexpr auto kSpin = std::chrono::microseconds(200);

// One spin-wait iteration: a CPU pause hint, no system call.
inline void cpu_relax() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#else
  std::this_thread::yield();
#endif
}
}  // namespace

ThreadPool::ThreadPool(int num_threads) {
  const int workers = num_threads > 1 ? num_threads - 1 : 0;
  workers_.reserve(static_cast<size_t>(workers));
  for (int i = 0; i < workers; ++i) workers_.emplace_back([this] { worker_loop(); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_.store(true);
  }
  cv_.notify_all();
  for (auto& t : workers_) t.join();
}

void ThreadPool::run_chunks() {
  for (;;) {
    const size_t b = next_.fetch_add(grain_, std::memory_order_relaxed);
    if (b >= job_n_) return;
    const size_t e = std::min(job_n_, b + grain_);
    try {
      (*job_)(b, e);
    } catch (...) {
      std::lock_guard<std::mutex> lock(error_mu_);
      if (!error_) error_ = std::current_exception();
    }
  }
}

void ThreadPool::parallel_for_chunks(size_t n, const std::function<void(size_t, size_t)>& f) {
  if (n == 0) return;
  if (workers_.empty()) {
    f(0, n);
    return;
  }
  // Publish the job: fields first, then the generation (release).
  job_ = &f;
  job_n_ = n;
  grain_ = std::max<size_t>(1, n / (static_cast<size_t>(size()) * 8));
  next_.store(0, std::memory_order_relaxed);
  error_ = nullptr;
  active_.store(static_cast<int>(workers_.size()), std::memory_order_relaxed);
  {
    std::lock_guard<std::mutex> lock(mu_);
    generation_.fetch_add(1, std::memory_order_release);
  }
  cv_.notify_all();
  run_chunks();
  // Wait for the workers to leave the job (they finish their last chunk).
  while (active_.load(std::memory_order_acquire) > 0) cpu_relax();
  job_ = nullptr;
  if (error_) std::rethrow_exception(error_);
}

void ThreadPool::worker_loop() {
  uint64_t seen = 0;
  for (;;) {
    // Spin briefly for the next job, then sleep.
    const auto until = std::chrono::steady_clock::now() + kSpin;
    while (generation_.load(std::memory_order_acquire) == seen && !stop_.load() &&
           std::chrono::steady_clock::now() < until) {
      for (int k = 0; k < 64; ++k) cpu_relax();
    }
    if (generation_.load(std::memory_order_acquire) == seen && !stop_.load()) {
      std::unique_lock<std::mutex> lock(mu_);
      cv_.wait(lock, [&] { return stop_.load() || generation_.load() != seen; });
    }
    if (stop_.load()) return;
    seen = generation_.load(std::memory_order_acquire);
    run_chunks();
    active_.fetch_sub(1, std::memory_order_acq_rel);
  }
}

}  // namespace coadm
