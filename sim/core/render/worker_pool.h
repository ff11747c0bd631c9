#pragma once
// A fixed set of worker threads for the renderer's per-frame loops, so a frame does not pay
// for creating threads. Internal to sim/core/render.
//
// Thread safety: ParallelFor must not be called concurrently on one pool (one Renderer per
// thread, as renderer.h says).

#include <condition_variable>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

#include "absl/base/thread_annotations.h"

namespace cell::sim::internal {

class WorkerPool {
 public:
  /// `threads` >= 1 in total: the calling thread plus threads - 1 workers.
  explicit WorkerPool(int threads);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  /// Runs fn(i) for every i in [0, n) on the calling thread and the workers, handing out
  /// indices dynamically; returns when all are done. Workers run with flush-to-zero and
  /// denormals-are-zero (Embree's advice). Results must not depend on which thread ran which i.
  void ParallelFor(int n, const std::function<void(int)>& fn);

  int threads() const { return static_cast<int>(workers_.size()) + 1; }

 private:
  void WorkerLoop();
  void RunJob();

  std::vector<std::thread> workers_;
  std::mutex mu_;
  std::condition_variable wake_, done_;
  const std::function<void(int)>* job_ ABSL_GUARDED_BY(mu_) = nullptr;
  int n_ ABSL_GUARDED_BY(mu_) = 0;
  int next_ ABSL_GUARDED_BY(mu_) = 0;
  uint64_t generation_ ABSL_GUARDED_BY(mu_) = 0;
  int busy_ ABSL_GUARDED_BY(mu_) = 0;  // workers still inside the current job
  bool stop_ ABSL_GUARDED_BY(mu_) = false;
};

/// Sets flush-to-zero and denormals-are-zero for its scope and restores the caller's mode.
class ScopedFastFloat {
 public:
  ScopedFastFloat();
  ~ScopedFastFloat();
  ScopedFastFloat(const ScopedFastFloat&) = delete;
  ScopedFastFloat& operator=(const ScopedFastFloat&) = delete;

 private:
  unsigned saved_ = 0;
};

}  // namespace cell::sim::internal
