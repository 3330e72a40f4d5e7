#include "core/util/parallel.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace mc {

int DefaultThreadCount() { return std::max(1u, std::thread::hardware_concurrency()); }

void ParallelFor(int64_t begin, int64_t end, int num_threads,
                 const std::function<void(int64_t index, int worker)>& body, int64_t chunk_size) {
  if (end <= begin) return;
  chunk_size = std::max<int64_t>(1, chunk_size);
  int64_t chunks = (end - begin + chunk_size - 1) / chunk_size;
  int threads = static_cast<int>(std::clamp<int64_t>(num_threads, 1, chunks));
  if (threads == 1) {
    for (int64_t i = begin; i < end; ++i) body(i, 0);
    return;
  }
  std::atomic<int64_t> next{begin};
  std::atomic<bool> failed{false};
  std::exception_ptr first_error;
  std::mutex error_mutex;
  auto work = [&](int worker) {
    while (!failed.load(std::memory_order_relaxed)) {
      int64_t start = next.fetch_add(chunk_size);
      if (start >= end) break;
      int64_t stop = std::min(end, start + chunk_size);
      try {
        for (int64_t i = start; i < stop; ++i) body(i, worker);
      } catch (...) {
        std::lock_guard lock(error_mutex);
        if (!first_error) first_error = std::current_exception();
        failed = true;
      }
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(threads - 1);
  for (int t = 1; t < threads; ++t) pool.emplace_back(work, t);
  work(0);
  for (auto& thread : pool) thread.join();
  if (first_error) std::rethrow_exception(first_error);
}

}  // namespace mc
