#pragma once

#include <cstdint>
#include <functional>

namespace mc {

// The number of hardware threads (at least 1); the default of `--threads`.
int DefaultThreadCount();

// Calls body(index, worker) for every index in [begin, end) on up to
// `num_threads` threads (worker in [0, num_threads)), handing out indices in
// chunks so that uneven frames balance. Per-worker workspaces indexed by
// `worker` keep the hot loop allocation-free. The first exception thrown by a
// body stops the hand-out and is rethrown on the calling thread.
void ParallelFor(int64_t begin, int64_t end, int num_threads,
                 const std::function<void(int64_t index, int worker)>& body,
                 int64_t chunk_size = 1);

}  // namespace mc
