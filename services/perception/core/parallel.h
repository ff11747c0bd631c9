#pragma once
// A deterministic parallel-for over [0, n) on up to `threads` std::threads (the calling thread
// is one of them); results must be written to per-index slots. Internal to the perception core.

#include <algorithm>
#include <atomic>
#include <thread>
#include <vector>

namespace cell::perception::internal {

template <typename F>
void ParallelFor(int n, int threads, F&& fn) {
  if (n <= 0) return;
  threads = std::max(1, std::min(threads, n));
  if (threads == 1) {
    for (int i = 0; i < n; ++i) fn(i);
    return;
  }
  std::atomic<int> next{0};
  auto work = [&] {
    for (int i = next.fetch_add(1); i < n; i = next.fetch_add(1)) fn(i);
  };
  std::vector<std::thread> pool;
  pool.reserve(threads - 1);
  for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
}

}  // namespace cell::perception::internal
