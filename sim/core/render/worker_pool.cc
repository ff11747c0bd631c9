#include "sim/core/render/worker_pool.h"

#if defined(__SSE__)
#include <xmmintrin.h>
#endif

namespace cell::sim::internal {

#if defined(__SSE__)
ScopedFastFloat::ScopedFastFloat() : saved_(_mm_getcsr()) { _mm_setcsr(saved_ | 0x8040); }
ScopedFastFloat::~ScopedFastFloat() { _mm_setcsr(saved_); }
#else
ScopedFastFloat::ScopedFastFloat() = default;
ScopedFastFloat::~ScopedFastFloat() = default;
#endif

WorkerPool::WorkerPool(int threads) {
  for (int t = 1; t < threads; ++t) workers_.emplace_back([this] { WorkerLoop(); });
}

WorkerPool::~WorkerPool() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  wake_.notify_all();
  for (std::thread& t : workers_) t.join();
}

void WorkerPool::ParallelFor(int n, const std::function<void(int)>& fn) {
  if (n <= 0) return;
  {
    std::lock_guard<std::mutex> lock(mu_);
    job_ = &fn;
    n_ = n;
    next_ = 0;
    ++generation_;
    busy_ = static_cast<int>(workers_.size());
  }
  wake_.notify_all();
  {
    ScopedFastFloat fast_float;
    RunJob();
  }
  std::unique_lock<std::mutex> lock(mu_);
  done_.wait(lock, [this] { return busy_ == 0; });
  job_ = nullptr;
}

void WorkerPool::RunJob() {
  for (;;) {
    const std::function<void(int)>* job;
    int i;
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (job_ == nullptr || next_ >= n_) return;
      job = job_;
      i = next_++;
    }
    (*job)(i);
  }
}

void WorkerPool::WorkerLoop() {
  ScopedFastFloat fast_float;
  uint64_t seen = 0;
  for (;;) {
    {
      std::unique_lock<std::mutex> lock(mu_);
      wake_.wait(lock, [&] { return stop_ || generation_ != seen; });
      if (stop_) return;
      seen = generation_;
    }
    RunJob();
    bool last;
    {
      std::lock_guard<std::mutex> lock(mu_);
      last = --busy_ == 0;
    }
    if (last) done_.notify_one();
  }
}

}  // namespace cell::sim::internal
