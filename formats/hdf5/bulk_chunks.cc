#include "formats/hdf5/bulk_chunks.h"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "core/util/error.h"
#include "core/util/parallel.h"
#include "formats/hdf5/chunk_compression.h"
#include "formats/hdf5/handle.h"

namespace mc::h5 {
namespace {

constexpr int kMaxRank = 3;

struct BulkLayout {
  int rank = 0;
  hsize_t dims[kMaxRank] = {};
  hsize_t chunk_rows = 0;
  size_t row_bytes = 0;
  size_t element_size = 0;
  bool shuffle = false;  // filter 0 is the shuffle, filter 1 the deflate
  int level = 0;
  size_t chunk_bytes() const { return static_cast<size_t>(chunk_rows) * row_bytes; }
  // The filter-mask bit that says the deflate was skipped for a chunk.
  uint32_t deflate_bit() const { return shuffle ? 2u : 1u; }
};

// The layout when the dataset is chunked along its first axis only (whole
// rows per chunk), filtered by [shuffle,] deflate, and stored as
// `memory_type`; nullopt otherwise.
std::optional<BulkLayout> FindBulkLayout(hid_t dataset, hid_t memory_type) {
  BulkLayout layout;
  DatatypeHandle stored(H5Dget_type(dataset));
  if (!stored || H5Tequal(stored.get(), memory_type) <= 0) return std::nullopt;
  layout.element_size = H5Tget_size(memory_type);
  if (layout.element_size == 0) return std::nullopt;
  DataspaceHandle space(H5Dget_space(dataset));
  if (!space) return std::nullopt;
  layout.rank = H5Sget_simple_extent_ndims(space.get());
  if (layout.rank < 1 || layout.rank > kMaxRank) return std::nullopt;
  H5Sget_simple_extent_dims(space.get(), layout.dims, nullptr);
  PropertyListHandle dcpl(H5Dget_create_plist(dataset));
  if (!dcpl || H5Pget_layout(dcpl.get()) != H5D_CHUNKED) return std::nullopt;
  hsize_t chunk[kMaxRank] = {};
  if (H5Pget_chunk(dcpl.get(), layout.rank, chunk) != layout.rank) return std::nullopt;
  layout.row_bytes = layout.element_size;
  for (int i = 1; i < layout.rank; ++i) {
    if (chunk[i] != layout.dims[i]) return std::nullopt;
    layout.row_bytes *= layout.dims[i];
  }
  layout.chunk_rows = chunk[0];
  if (layout.chunk_rows == 0 || layout.row_bytes == 0 || layout.dims[0] == 0) return std::nullopt;
  const int filters = H5Pget_nfilters(dcpl.get());
  if (filters < 1 || filters > 2) return std::nullopt;
  for (int i = 0; i < filters; ++i) {
    unsigned flags = 0, config = 0, values[8] = {};
    size_t value_count = 8;
    const H5Z_filter_t id = H5Pget_filter2(dcpl.get(), static_cast<unsigned>(i), &flags,
                                           &value_count, values, 0, nullptr, &config);
    if (i == 0 && filters == 2) {
      if (id != H5Z_FILTER_SHUFFLE) return std::nullopt;
      layout.shuffle = true;
    } else {
      if (id != H5Z_FILTER_DEFLATE || value_count < 1 || values[0] < 1 || values[0] > 9) {
        return std::nullopt;
      }
      layout.level = static_cast<int>(values[0]);
    }
  }
  return layout;
}

// A per-thread byte buffer that grows and is never zeroed: each stage reads
// a dozen arrays of up to a few MB, and fresh zeroed buffers for each were a
// tenth of reading them (page faults and the memset).
class Scratch {
 public:
  uint8_t* Get(size_t size) {
    if (size > capacity_) {
      bytes_.reset(new uint8_t[size]);  // default-initialized: not zeroed
      capacity_ = size;
    }
    return bytes_.get();
  }

 private:
  std::unique_ptr<uint8_t[]> bytes_;
  size_t capacity_ = 0;
};

}  // namespace

namespace {

// Byte b of element i sits at i * element_size + b unshuffled and at
// b * elements + i shuffled; `shuffle` picks the direction. Element by
// element: the reference the vector blocks below are held to (and the tail
// after the last whole block of 16 elements).
void TransposeBytesScalar(const uint8_t* from, size_t elements, size_t first, size_t element_size,
                          uint8_t* to, bool shuffle) {
  for (size_t b = 0; b < element_size; ++b) {
    for (size_t i = first; i < elements; ++i) {
      if (shuffle) {
        to[b * elements + i] = from[i * element_size + b];
      } else {
        to[i * element_size + b] = from[b * elements + i];
      }
    }
  }
}

#if defined(__SSE2__)
// Blocks of 16 elements of K = 2, 4 or 8 bytes held in K vectors. A byte's
// place in the block is a (4 + log2 K)-bit number, element bits above byte
// bits unshuffled, byte bits above element bits shuffled (vector k is then
// plane k); one round of unpacking the bytes of vectors k and k + K / 2 into
// vectors 2k and 2k + 1 rotates that number left by one bit. Shuffling is the
// rotation by 4 (four rounds), unshuffling by log2 K: the bytes only move, so
// the result is the scalar loop's bit for bit.
template <size_t K>
void UnpackRound(__m128i* v) {
  constexpr size_t kHalf = K / 2;
  __m128i next[K];
  for (size_t k = 0; k < kHalf; ++k) {
    next[2 * k] = _mm_unpacklo_epi8(v[k], v[k + kHalf]);
    next[2 * k + 1] = _mm_unpackhi_epi8(v[k], v[k + kHalf]);
  }
  for (size_t k = 0; k < K; ++k) v[k] = next[k];
}

// Returns the elements done (a multiple of 16); the rest is the caller's.
template <size_t K>
size_t TransposeBlocks(const uint8_t* from, size_t elements, uint8_t* to, bool shuffle) {
  constexpr int kLog2 = K == 2 ? 1 : K == 4 ? 2 : 3;
  const size_t blocks = elements / 16;
  __m128i v[K];
  for (size_t block = 0; block < blocks; ++block) {
    const size_t i = block * 16;
    if (shuffle) {
      for (size_t k = 0; k < K; ++k) {
        v[k] = _mm_loadu_si128(reinterpret_cast<const __m128i*>(from + i * K + 16 * k));
      }
      for (int r = 0; r < 4; ++r) UnpackRound<K>(v);
      for (size_t k = 0; k < K; ++k) {
        _mm_storeu_si128(reinterpret_cast<__m128i*>(to + k * elements + i), v[k]);
      }
    } else {
      for (size_t k = 0; k < K; ++k) {
        v[k] = _mm_loadu_si128(reinterpret_cast<const __m128i*>(from + k * elements + i));
      }
      for (int r = 0; r < kLog2; ++r) UnpackRound<K>(v);
      for (size_t k = 0; k < K; ++k) {
        _mm_storeu_si128(reinterpret_cast<__m128i*>(to + i * K + 16 * k), v[k]);
      }
    }
  }
  return blocks * 16;
}
#endif

void TransposeBytes(const void* in, size_t size, size_t element_size, void* out, bool shuffle) {
  const auto* from = static_cast<const uint8_t*>(in);
  auto* to = static_cast<uint8_t*>(out);
  const size_t elements = element_size > 1 ? size / element_size : 0;
  if (elements <= 1) {
    std::memcpy(to, from, size);
    return;
  }
  size_t done = 0;
#if defined(__SSE2__)
  if (element_size == 8) done = TransposeBlocks<8>(from, elements, to, shuffle);
  if (element_size == 4) done = TransposeBlocks<4>(from, elements, to, shuffle);
  if (element_size == 2) done = TransposeBlocks<2>(from, elements, to, shuffle);
#endif
  TransposeBytesScalar(from, elements, done, element_size, to, shuffle);
  const size_t tail = elements * element_size;
  std::memcpy(to + tail, from + tail, size - tail);
}

}  // namespace

void ShuffleBytes(const void* in, size_t size, size_t element_size, void* out) {
  TransposeBytes(in, size, element_size, out, true);
}

void UnshuffleBytes(const void* in, size_t size, size_t element_size, void* out) {
  TransposeBytes(in, size, element_size, out, false);
}

bool DeflateLikelyPays(const uint8_t* data, size_t size, size_t element_size, bool shuffled,
                       int level, double ratio) {
  if (ratio >= 1.0) return true;
  const size_t planes = shuffled && element_size > 1 ? element_size : 1;
  const size_t plane = size / planes;
  const size_t take = std::min(plane, kDeflateSamplePerPlane);
  if (take * planes >= size) return true;  // small: deflate it whole
  thread_local std::vector<uint8_t> sample, deflated;
  sample.resize(take * planes);
  for (size_t b = 0; b < planes; ++b) std::memcpy(&sample[b * take], data + b * plane, take);
  if (DeflateChunk(sample.data(), sample.size(), level, &deflated) != 0) return false;
  return static_cast<double>(deflated.size()) < ratio * static_cast<double>(sample.size());
}

namespace {

// One chunk as stored: its bytes and whether the deflate was skipped.
struct EncodedChunk {
  std::vector<uint8_t> bytes;
  bool deflate_skipped = false;
};

// Encodes chunk `index` (rows from index * chunk_rows) of `values` as
// WriteBulkChunks stores it: the edge chunk padded with the fill value 0,
// shuffled, deflated where a sample says it pays. No HDF5 call: any thread.
void EncodeChunk(const BulkLayout& layout, const uint8_t* values, size_t index,
                 double deflate_below_ratio, EncodedChunk* out) {
  const size_t chunk_bytes = layout.chunk_bytes();
  const hsize_t first = static_cast<hsize_t>(index) * layout.chunk_rows;
  const size_t rows = static_cast<size_t>(std::min(layout.chunk_rows, layout.dims[0] - first));
  thread_local std::vector<uint8_t> padded, shuffled;
  const uint8_t* chunk = values + first * layout.row_bytes;
  if (rows < layout.chunk_rows) {  // the edge chunk: rows past the end hold the fill value 0
    padded.assign(chunk_bytes, 0);
    std::memcpy(padded.data(), chunk, rows * layout.row_bytes);
    chunk = padded.data();
  }
  if (layout.shuffle) {
    shuffled.resize(chunk_bytes);
    ShuffleBytes(chunk, chunk_bytes, layout.element_size, shuffled.data());
    chunk = shuffled.data();
  }
  const bool deflate = DeflateLikelyPays(chunk, chunk_bytes, layout.element_size, layout.shuffle,
                                         layout.level, deflate_below_ratio);
  const uint32_t skipped =
      deflate ? DeflateChunk(chunk, chunk_bytes, layout.level, &out->bytes) : 1;
  if (!deflate) out->bytes.assign(chunk, chunk + chunk_bytes);
  out->deflate_skipped = skipped != 0;
}

bool WriteEncodedChunk(hid_t dataset, const BulkLayout& layout, size_t index,
                       const EncodedChunk& chunk) {
  const hsize_t offset[kMaxRank] = {static_cast<hsize_t>(index) * layout.chunk_rows, 0, 0};
  return H5Dwrite_chunk(dataset, H5P_DEFAULT, chunk.deflate_skipped ? layout.deflate_bit() : 0u,
                        offset, chunk.bytes.size(), chunk.bytes.data()) >= 0;
}

size_t ChunkCount(const BulkLayout& layout) {
  return static_cast<size_t>((layout.dims[0] + layout.chunk_rows - 1) / layout.chunk_rows);
}

// A dataset whose chunks wait for DeferredBulkWrites::Finish: its handle
// held open, the values copied, the chunks encoded there.
struct PendingWrite {
  hid_t dataset = H5I_INVALID_HID;
  BulkLayout layout;
  std::vector<uint8_t> values;
  double deflate_below_ratio = 1.0;
  std::vector<EncodedChunk> chunks;
};

}  // namespace

struct DeferredBulkWrites::Queue {
  std::vector<PendingWrite> writes;
};

namespace {
thread_local DeferredBulkWrites::Queue* deferred_queue = nullptr;
}  // namespace

DeferredBulkWrites::DeferredBulkWrites(int threads, size_t min_parallel_bytes)
    : threads_(std::max(1, threads)),
      min_parallel_bytes_(min_parallel_bytes),
      queue_(std::make_unique<Queue>()) {
  MC_CHECK(deferred_queue == nullptr) << "DeferredBulkWrites nested on one thread";
  deferred_queue = queue_.get();
}

DeferredBulkWrites::~DeferredBulkWrites() {
  if (deferred_queue == queue_.get()) deferred_queue = nullptr;
  for (PendingWrite& write : queue_->writes) H5Idec_ref(write.dataset);
}

void DeferredBulkWrites::Finish(const std::string& file_name) {
  deferred_queue = nullptr;                      // from here on writes go straight to the file
  std::vector<std::pair<size_t, size_t>> items;  // (write, chunk)
  size_t bytes = 0;
  for (size_t w = 0; w < queue_->writes.size(); ++w) {
    PendingWrite& write = queue_->writes[w];
    write.chunks.resize(ChunkCount(write.layout));
    for (size_t c = 0; c < write.chunks.size(); ++c) items.emplace_back(w, c);
    bytes += write.values.size();
  }
  const int threads = bytes < min_parallel_bytes_ ? 1 : threads_;
  ParallelFor(0, static_cast<int64_t>(items.size()), threads, [&](int64_t i, int) {
    PendingWrite& write = queue_->writes[items[i].first];
    EncodeChunk(write.layout, write.values.data(), items[i].second, write.deflate_below_ratio,
                &write.chunks[items[i].second]);
  });
  // In the order they were written, as WriteBulkChunks would have.
  std::vector<PendingWrite> writes = std::move(queue_->writes);
  queue_->writes.clear();
  bool ok = true;
  std::string failed;
  for (PendingWrite& write : writes) {
    for (size_t c = 0; ok && c < write.chunks.size(); ++c) {
      ok = WriteEncodedChunk(write.dataset, write.layout, c, write.chunks[c]);
      if (!ok) {
        char name[512] = {};
        H5Iget_name(write.dataset, name, sizeof(name));
        failed = name;
      }
    }
    H5Idec_ref(write.dataset);
  }
  if (!ok) {
    throw InputError(file_name, failed, "cannot write the dataset", "check free disk space");
  }
}

bool WriteBulkChunks(hid_t dataset, hid_t memory_type, const void* values, size_t count,
                     double deflate_below_ratio) {
  const std::optional<BulkLayout> layout = FindBulkLayout(dataset, memory_type);
  if (!layout || count * layout->element_size != layout->dims[0] * layout->row_bytes) return false;
  const auto* bytes = static_cast<const uint8_t*>(values);
  if (deferred_queue != nullptr) {
    if (H5Iinc_ref(dataset) < 0) return false;
    PendingWrite& write = deferred_queue->writes.emplace_back();
    write.dataset = dataset;
    write.layout = *layout;
    write.values.assign(bytes, bytes + count * layout->element_size);
    write.deflate_below_ratio = deflate_below_ratio;
    return true;
  }
  EncodedChunk chunk;
  for (size_t c = 0; c < ChunkCount(*layout); ++c) {
    EncodeChunk(*layout, bytes, c, deflate_below_ratio, &chunk);
    if (!WriteEncodedChunk(dataset, *layout, c, chunk)) return false;
  }
  return true;
}

bool ReadBulkChunks(hid_t dataset, hid_t memory_type, void* values, size_t count) {
  const std::optional<BulkLayout> layout = FindBulkLayout(dataset, memory_type);
  if (!layout || count * layout->element_size != layout->dims[0] * layout->row_bytes) return false;
  const size_t chunk_bytes = layout->chunk_bytes();
  thread_local Scratch stored_scratch, inflated_scratch, edge_scratch;
  auto* bytes = static_cast<uint8_t*>(values);
  for (hsize_t first = 0; first < layout->dims[0]; first += layout->chunk_rows) {
    const size_t rows = static_cast<size_t>(std::min(layout->chunk_rows, layout->dims[0] - first));
    const hsize_t offset[kMaxRank] = {first, 0, 0};
    unsigned mask = 0;
    haddr_t address = HADDR_UNDEF;
    hsize_t size = 0;
    if (H5Dget_chunk_info_by_coord(dataset, offset, &mask, &address, &size) < 0 ||
        address == HADDR_UNDEF || size == 0 || size > chunk_bytes + chunk_bytes / 8 + 1024) {
      return false;
    }
    const std::span<const uint8_t> stored(stored_scratch.Get(static_cast<size_t>(size)),
                                          static_cast<size_t>(size));
    uint32_t read_mask = 0;
    if (H5Dread_chunk(dataset, H5P_DEFAULT, offset, &read_mask,
                      const_cast<uint8_t*>(stored.data())) < 0) {
      return false;
    }
    if ((read_mask & ~layout->deflate_bit()) != 0) return false;  // the shuffle skipped: unusual
    uint8_t* destination = bytes + first * layout->row_bytes;
    const bool whole = rows == layout->chunk_rows;
    uint8_t* target = whole ? destination : edge_scratch.Get(chunk_bytes);
    const bool deflated = (read_mask & layout->deflate_bit()) == 0;
    if (!deflated && stored.size() != chunk_bytes) return false;
    if (layout->shuffle) {
      const std::span<uint8_t> inflated(deflated ? inflated_scratch.Get(chunk_bytes) : nullptr,
                                        deflated ? chunk_bytes : 0);
      if (deflated && !InflateChunk(stored, inflated)) return false;
      UnshuffleBytes(deflated ? inflated.data() : stored.data(), chunk_bytes, layout->element_size,
                     target);
    } else if (deflated) {
      if (!InflateChunk(stored, std::span<uint8_t>(target, chunk_bytes))) return false;
    } else {
      std::memcpy(target, stored.data(), chunk_bytes);
    }
    if (!whole) std::memcpy(destination, target, rows * layout->row_bytes);
  }
  return true;
}

}  // namespace mc::h5
