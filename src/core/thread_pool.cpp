#include "core/thread_pool.hpp"

namespace coadm {

namespace {
// Chunk k of num_chunks over [0, n).
std::pair<size_t, size_t> chunk(size_t n, int k, int num_chunks) {
  const size_t b = n * static_cast<size_t>(k) / static_cast<size_t>(num_chunks);
  const size_t e = n * static_cast<size_t>(k + 1) / static_cast<size_t>(num_chunks);
  return {b, e};
}
}  // namespace

ThreadPool::ThreadPool(int num_threads) {
  const int workers = num_threads > 1 ? num_threads - 1 : 0;
  workers_.reserve(static_cast<size_t>(workers));
  for (int i = 0; i < workers; ++i) workers_.emplace_back([this, i] { worker_loop(i + 1); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  cv_start_.notify_all();
  for (auto& t : workers_) t.join();
}

void ThreadPool::parallel_for_chunks(size_t n, const std::function<void(size_t, size_t)>& f) {
  if (n == 0) return;
  const int chunks = size();
  if (chunks == 1) {
    f(0, n);
    return;
  }
  {
    std::lock_guard<std::mutex> lock(mu_);
    job_ = &f;
    job_n_ = n;
    pending_ = chunks - 1;
    error_ = nullptr;
    ++generation_;
  }
  cv_start_.notify_all();
  std::exception_ptr local_error;
  try {
    auto [b, e] = chunk(n, 0, chunks);
    if (b < e) f(b, e);
  } catch (...) {
    local_error = std::current_exception();
  }
  std::unique_lock<std::mutex> lock(mu_);
  cv_done_.wait(lock, [this] { return pending_ == 0; });
  job_ = nullptr;
  if (local_error) std::rethrow_exception(local_error);
  if (error_) std::rethrow_exception(error_);
}

void ThreadPool::worker_loop(int worker_index) {
  uint64_t seen = 0;
  for (;;) {
    const std::function<void(size_t, size_t)>* job;
    size_t n;
    {
      std::unique_lock<std::mutex> lock(mu_);
      cv_start_.wait(lock, [&] { return stop_ || generation_ != seen; });
      if (stop_) return;
      seen = generation_;
      job = job_;
      n = job_n_;
    }
    std::exception_ptr err;
    try {
      auto [b, e] = chunk(n, worker_index, size());
      if (b < e) (*job)(b, e);
    } catch (...) {
      err = std::current_exception();
    }
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (err && !error_) error_ = err;
      if (--pending_ == 0) cv_done_.notify_one();
    }
  }
}

}  // namespace coadm
