#pragma once

// A thin layer over the HDF5 C API (1.10, serial): files on disk or in memory,
// datasets addressed by absolute path ("/centroids/x"), typed whole-dataset
// reads and writes, extendible datasets, direct chunk writes, string and
// numeric attributes.
//
// Errors: every failure of bad input or I/O throws mc::InputError naming the
// file (File::name(), the target path rather than a temporary) and the dataset
// or attribute path, with HDF5's error stack folded into the message (HDF5's own
// printing to stderr is silenced). Wrong use of the layer (a rank outside 1-3,
// a value count that does not match the shape) is a bug: MC_CHECK.
//
// Strings are stored as variable-length UTF-8, which h5py 3 returns as `str`
// for attributes and via `.asstr()` for datasets; readers also accept
// fixed-length strings (as h5py writes from numpy bytes arrays).

#include <hdf5.h>

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "formats/hdf5/handle.h"

namespace mc::h5 {

using Dims = std::vector<hsize_t>;

// In an expected shape: any extent is fine along this axis.
inline constexpr int64_t kAnyDim = -1;

// The numeric element types of the typed helpers.
enum class NumberKind { kFloat, kSigned, kUnsigned };
struct NumberType {
  NumberKind kind;
  size_t size;  // bytes
};

template <typename T>
constexpr NumberType NumberTypeOf();
template <>
constexpr NumberType NumberTypeOf<double>() {
  return {NumberKind::kFloat, 8};
}
template <>
constexpr NumberType NumberTypeOf<float>() {
  return {NumberKind::kFloat, 4};
}
template <>
constexpr NumberType NumberTypeOf<int64_t>() {
  return {NumberKind::kSigned, 8};
}
template <>
constexpr NumberType NumberTypeOf<int32_t>() {
  return {NumberKind::kSigned, 4};
}
template <>
constexpr NumberType NumberTypeOf<int16_t>() {
  return {NumberKind::kSigned, 2};
}
template <>
constexpr NumberType NumberTypeOf<int8_t>() {
  return {NumberKind::kSigned, 1};
}
template <>
constexpr NumberType NumberTypeOf<uint64_t>() {
  return {NumberKind::kUnsigned, 8};
}
template <>
constexpr NumberType NumberTypeOf<uint32_t>() {
  return {NumberKind::kUnsigned, 4};
}
template <>
constexpr NumberType NumberTypeOf<uint16_t>() {
  return {NumberKind::kUnsigned, 2};
}
template <>
constexpr NumberType NumberTypeOf<uint8_t>() {
  return {NumberKind::kUnsigned, 1};
}

// H5T_NATIVE_* of a number type (owned by the library, never closed).
hid_t NativeTypeId(const NumberType& type);
// "32-bit floating-point", "8-bit unsigned integer".
std::string DescribeNumberType(const NumberType& type);
// Describes any stored HDF5 datatype the same way ("text", "compound", ...).
std::string DescribeDatatype(hid_t type);
// "[10, 2, 3]"; kAnyDim prints as "*".
std::string ShapeText(const std::vector<int64_t>& dims);
std::string ShapeText(const Dims& dims);

struct DatasetOptions {
  // Chunk shape; empty: chosen when the dataset needs chunks (deflate or
  // extendible): whole rows along the first axis, about 1 MiB per chunk.
  Dims chunk;
  // 0: no compression; 1-9: zlib deflate (gzip in h5py), after a byte shuffle.
  int deflate_level = 0;
  bool shuffle = true;
  // With deflate_level > 0: whole-dataset writes deflate a chunk only where
  // a sample of it (the start of each shuffled byte plane) deflates to less
  // than this share of its size; other chunks are stored shuffled, the
  // deflate skipped in the chunk's filter mask (as for a chunk deflate does
  // not shrink), which every HDF5 reader honours. 1: every chunk that
  // shrinks is deflated. Measured values (positions, angles) shrink only
  // 1.1-1.2x and deflate slowest per byte (formats/SPEC.md, "Bulk arrays").
  double deflate_below_ratio = 1.0;
  // The first axis is unlimited (Dataset::Append / Resize); implies chunks.
  bool extendible = false;
};

// Where a chunk sits in the file (tests, damage reports).
struct ChunkInfo {
  haddr_t address = HADDR_UNDEF;
  hsize_t size = 0;
  unsigned filter_mask = 0;
};

class File;

// An open dataset. Reads check the stored type against the requested one and
// throw InputError naming the file and the dataset when they do not fit.
class Dataset {
 public:
  Dataset() = default;
  Dataset(Dataset&&) = default;
  Dataset& operator=(Dataset&&) = default;

  const std::string& path() const { return path_; }
  const std::string& file_name() const { return file_name_; }
  hid_t id() const { return handle_.get(); }
  bool valid() const { return handle_.valid(); }

  // The current extent (empty for a scalar dataset).
  Dims dims() const;
  // The stored element datatype (owned by the caller).
  DatatypeHandle StoredType() const;
  Dims ChunkDims() const;  // empty when not chunked

  // Throws InputError unless the stored values can be read as `type` without
  // changing their class: floats as floats, integers as integers whose range
  // holds every stored value.
  void CheckType(const NumberType& type) const;
  // Throws InputError unless the rank and every extent (other than kAnyDim)
  // match.
  void CheckDims(const std::vector<int64_t>& expected) const;

  // Writes the whole dataset; values.size() must equal the product of dims().
  template <typename T>
  void Write(std::span<const T> values) {
    WriteRaw(NumberTypeOf<T>(), values.data(), values.size());
  }
  // Reads the whole dataset (type checked).
  template <typename T>
  std::vector<T> Read() const {
    std::vector<T> values(ElementCount());
    ReadRaw(NumberTypeOf<T>(), values.data(), values.size());
    return values;
  }
  // Reads rows [first, first + count) along the first axis into `out`
  // (count × the row's element count values).
  template <typename T>
  void ReadRows(hsize_t first, hsize_t count, T* out) const {
    ReadRowsRaw(NumberTypeOf<T>(), first, count, out);
  }
  // Extendible datasets: appends whole rows (values.size() a multiple of the
  // row's element count) at the end of the first axis.
  template <typename T>
  void Append(std::span<const T> values) {
    AppendRaw(NumberTypeOf<T>(), values.data(), values.size());
  }
  // Sets the extent of the first axis (extendible datasets; rows appear with
  // the fill value, and chunks never written take no space).
  void Resize(hsize_t rows);
  // Writes one stored chunk as is (H5Dwrite_chunk): `bytes` must already be
  // what the filter pipeline would produce, minus the filters whose bit is set
  // in `filter_mask` (bit 0: the first filter was skipped for this chunk).
  void WriteChunk(const Dims& offset, const void* bytes, size_t size, uint32_t filter_mask = 0);
  // Where the chunk at `offset` is stored; nullopt when it was never written.
  std::optional<ChunkInfo> ChunkAt(const Dims& offset) const;
  // Reads the stored bytes of the chunk at `offset` as they are in the file
  // (H5Dread_chunk: no filter run) into *bytes, and its filter mask. False
  // when the chunk was never written; throws InputError when it cannot be
  // read. The caller decodes (chunk_compression.h), e.g. on another thread.
  bool ReadChunk(const Dims& offset, std::vector<uint8_t>* bytes, uint32_t* filter_mask) const;
  // The ids of the dataset's filters, in pipeline order (empty: none).
  std::vector<int> FilterIds() const;
  // ChunkDims() and FilterIds() from one copy of the creation properties
  // (H5Dget_create_plist copies them: a frames file's open asks per camera).
  struct ChunkLayout {
    Dims chunk;                   // empty when not chunked
    std::vector<int> filter_ids;  // pipeline order
  };
  ChunkLayout Layout() const;

  // Untyped forms of the above.
  void WriteRaw(const NumberType& type, const void* values, size_t count);
  void ReadRaw(const NumberType& type, void* values, size_t count) const;
  void ReadRowsRaw(const NumberType& type, hsize_t first, hsize_t count, void* out) const;
  void AppendRaw(const NumberType& type, const void* values, size_t count);
  size_t ElementCount() const;

 private:
  friend class File;
  Dataset(DatasetHandle handle, std::string file_name, std::string path)
      : handle_(std::move(handle)), file_name_(std::move(file_name)), path_(std::move(path)) {}
  size_t RowElementCount() const;

  DatasetHandle handle_;
  std::string file_name_;
  std::string path_;
  double deflate_below_ratio_ = 1.0;  // DatasetOptions' of its creation
};

// An HDF5 file on disk or in memory. Move-only; closing is explicit (Close()
// reports a failed final write); the destructor closes quietly.
class File {
 public:
  enum class Mode { kReadOnly, kReadWrite };

  // Opens an existing file. Errors name the file: missing, a directory, no
  // permission, not an HDF5 file (no signature), truncated, locked by another
  // process, damaged.
  static File Open(const std::string& path, Mode mode = Mode::kReadOnly);
  // Creates (truncates) `path`. `display_name` is the name errors use (the
  // target of an AtomicOutputFile rather than its temporary); default `path`.
  static File Create(const std::string& path, const std::string& display_name = "");
  // Opens a file image held in memory (read only); `name` is for messages.
  static File OpenFromMemory(std::span<const uint8_t> bytes, const std::string& name);
  // Creates an empty file in memory (HDF5's core driver, no backing file);
  // ToBytes() returns its image.
  static File CreateInMemory(const std::string& name = "<memory>");

  File() = default;
  File(File&&) = default;
  File& operator=(File&&) = default;

  bool is_open() const { return handle_.valid(); }
  // The name for messages.
  const std::string& name() const { return name_; }
  hid_t id() const { return handle_.get(); }
  bool in_memory() const { return in_memory_; }

  // The whole file as bytes (flushes first); works for files on disk too.
  std::vector<uint8_t> ToBytes() const;
  // Writes HDF5's caches to the file (the file is then readable as of now).
  void Flush();
  // Flush(), then fdatasync() so the data survive a power loss (disk files).
  void Sync();
  // The descriptor HDF5 reads the file through, for reading stored chunks
  // with pread(2) at ChunkInfo::address outside HDF5 (several threads at
  // once: HDF5's own reads use pread too); -1 when there is none (a file in
  // memory) or chunk addresses are not file offsets (a user block).
  // Valid while the file is open.
  int ChunkReadDescriptor() const;
  // Flushes and closes; throws InputError when the final writes fail.
  void Close();

  // Objects. Paths are absolute ("/centroids/x"); "/" is the root group.
  bool Exists(const std::string& path) const;
  bool IsGroup(const std::string& path) const;
  bool IsDataset(const std::string& path) const;
  // Creates the group and any missing parents; an existing group is fine.
  void CreateGroup(const std::string& path);
  // Names of the links in a group, in name order.
  std::vector<std::string> ListGroup(const std::string& path) const;
  void Delete(const std::string& path);
  // Copies the object (group with all it holds, or dataset) to `destination`.
  void CopyObject(const std::string& path, File& destination,
                  const std::string& destination_path) const;
  // Copies every attribute of the object at `path` to the object at
  // `destination_path` of `destination` (replacing same-named ones).
  void CopyAttributes(const std::string& path, File& destination,
                      const std::string& destination_path) const;

  // Numeric datasets of rank 1 to 3. Creating makes missing parent groups.
  Dataset CreateDataset(const std::string& path, const NumberType& type, const Dims& dims,
                        const DatasetOptions& options = {});
  template <typename T>
  Dataset CreateDataset(const std::string& path, const Dims& dims,
                        const DatasetOptions& options = {}) {
    return CreateDataset(path, NumberTypeOf<T>(), dims, options);
  }
  // Throws InputError naming the dataset when it is missing or not a dataset.
  Dataset OpenDataset(const std::string& path) const;

  template <typename T>
  void WriteDataset(const std::string& path, std::span<const T> values, const Dims& dims,
                    const DatasetOptions& options = {}) {
    CreateDataset<T>(path, dims, options).Write(values);
  }
  template <typename T>
  void WriteDataset(const std::string& path, const std::vector<T>& values, const Dims& dims,
                    const DatasetOptions& options = {}) {
    WriteDataset<T>(path, std::span<const T>(values), dims, options);
  }
  // Reads a whole numeric dataset after checking its type and shape
  // (`expected_dims`, kAnyDim for any extent); `dims` receives the shape.
  template <typename T>
  std::vector<T> ReadDataset(const std::string& path, const std::vector<int64_t>& expected_dims,
                             Dims* dims = nullptr) const {
    Dataset dataset = OpenDataset(path);
    dataset.CheckDims(expected_dims);
    dataset.CheckType(NumberTypeOf<T>());
    if (dims != nullptr) *dims = dataset.dims();
    return dataset.Read<T>();
  }

  // Text datasets: a scalar string, or a 1-D list of strings.
  void WriteString(const std::string& path, std::string_view text);
  std::string ReadString(const std::string& path) const;
  void WriteStringList(const std::string& path, const std::vector<std::string>& strings);
  std::vector<std::string> ReadStringList(const std::string& path) const;

  // Attributes of the object at `object_path` ("/" for the root group). A
  // write replaces an attribute of the same name.
  bool HasAttribute(const std::string& object_path, const std::string& name) const;
  void DeleteAttribute(const std::string& object_path, const std::string& name);
  void WriteStringAttribute(const std::string& object_path, const std::string& name,
                            std::string_view value);
  std::string ReadStringAttribute(const std::string& object_path, const std::string& name) const;
  void WriteStringListAttribute(const std::string& object_path, const std::string& name,
                                const std::vector<std::string>& values);
  std::vector<std::string> ReadStringListAttribute(const std::string& object_path,
                                                   const std::string& name) const;
  void WriteNumberAttributeRaw(const std::string& object_path, const std::string& name,
                               const NumberType& type, const void* values, size_t count,
                               bool scalar);
  void ReadNumberAttributeRaw(const std::string& object_path, const std::string& name,
                              const NumberType& type, void* values, size_t count,
                              bool scalar) const;
  // The element count of a numeric attribute (1 for a scalar).
  size_t NumberAttributeSize(const std::string& object_path, const std::string& name) const;

  template <typename T>
  void WriteNumberAttribute(const std::string& object_path, const std::string& name, T value) {
    WriteNumberAttributeRaw(object_path, name, NumberTypeOf<T>(), &value, 1, true);
  }
  template <typename T>
  T ReadNumberAttribute(const std::string& object_path, const std::string& name) const {
    T value{};
    ReadNumberAttributeRaw(object_path, name, NumberTypeOf<T>(), &value, 1, true);
    return value;
  }
  template <typename T>
  void WriteNumberArrayAttribute(const std::string& object_path, const std::string& name,
                                 std::span<const T> values) {
    WriteNumberAttributeRaw(object_path, name, NumberTypeOf<T>(), values.data(), values.size(),
                            false);
  }
  template <typename T>
  std::vector<T> ReadNumberArrayAttribute(const std::string& object_path,
                                          const std::string& name) const {
    std::vector<T> values(NumberAttributeSize(object_path, name));
    ReadNumberAttributeRaw(object_path, name, NumberTypeOf<T>(), values.data(), values.size(),
                           false);
    return values;
  }

 private:
  File(FileHandle handle, std::string name, bool in_memory)
      : handle_(std::move(handle)), name_(std::move(name)), in_memory_(in_memory) {}
  std::string AttributePlace(const std::string& object_path, const std::string& name) const;

  FileHandle handle_;
  std::string name_;
  bool in_memory_ = false;
};

}  // namespace mc::h5
