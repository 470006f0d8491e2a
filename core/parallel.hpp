// nefem — a deterministic parallel loop over independent items.
//
// parallel_for(n, threads, f) calls f(i) once for every i in [0, n), on `threads` workers
// (0: std::thread::hardware_concurrency(); 1: in the calling thread, in order). Items are taken
// from a shared counter, so the order of the calls varies between runs: f must write only to
// storage owned by item i (and read shared data that nothing writes meanwhile). Then the
// results are the same bytes for any thread count. If calls throw, the exception of the
// smallest such i is rethrown once every worker has stopped: items are handed out in increasing
// order and every item handed out runs to its end, so each i below a failing one has run (items
// above it may not have), and which exception comes out does not depend on the thread count.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace nefem {

/// The worker count `threads` stands for (0: the machine's cores), never more than n or below 1.
inline int worker_count(int threads, std::size_t n) {
  std::size_t w = threads > 0 ? std::size_t(threads) : std::thread::hardware_concurrency();
  w = std::min(std::max<std::size_t>(w, 1), std::max<std::size_t>(n, 1));
  return static_cast<int>(w);
}

template <class F>
void parallel_for(std::size_t n, int threads, F&& f) {
  const int workers = worker_count(threads, n);
  if (workers <= 1) {
    for (std::size_t i = 0; i < n; ++i) f(i);
    return;
  }
  std::atomic<std::size_t> next{0};
  std::atomic<bool> failed{false};
  std::mutex mutex;
  std::size_t first_failure = n;
  std::exception_ptr error;
  const auto work = [&] {
    for (std::size_t i; !failed.load(std::memory_order_relaxed) && (i = next++) < n;) try {
        f(i);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(mutex);
        if (i < first_failure) {
          first_failure = i;
          error = std::current_exception();
        }
        failed = true;
      }
  };
  std::vector<std::thread> pool;
  pool.reserve(workers - 1);
  for (int w = 1; w < workers; ++w) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace nefem
