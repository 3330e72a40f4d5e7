#include "formats/hdf5/hdf5_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <functional>

#include "core/util/error.h"
#include "core/util/std_streams.h"
#include "formats/hdf5/bulk_chunks.h"
#include "formats/hdf5/hdf5_error.h"
#include "formats/hdf5/image_check.h"
#include "formats/hdf5/plugins.h"

namespace mc::h5 {
namespace {

constexpr const char* kRebuildRemedy =
    "the file is damaged or was not written by this toolchain; rebuild it with the stage that "
    "wrote it (formats/SPEC.md describes the layout)";

// HDF5 looks for its signature at 0, 512, 1024, 2048, ... (a user block may
// come first).
constexpr unsigned char kSignature[8] = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};

bool HasSignature(uint64_t size, const std::function<bool(uint64_t, unsigned char*)>& read8) {
  for (uint64_t offset = 0; offset + 8 <= size; offset = offset == 0 ? 512 : offset * 2) {
    unsigned char bytes[8];
    if (!read8(offset, bytes)) return false;
    if (std::memcmp(bytes, kSignature, 8) == 0) return true;
  }
  return false;
}

// A failed read of a dataset: a filter HDF5 cannot apply here (a file
// repacked elsewhere, a plugin missing or not loaded) is named as such, else
// HDF5's own reason is given.
[[noreturn]] void ThrowReadError(hid_t dataset, const std::string& file, const std::string& path,
                                 const std::string& problem) {
  const std::string stack = TakeErrorStack();  // before RequireFilters' calls clear it
  RequireFilters(dataset, file, path);
  ThrowWithTakenStack(file, path, problem, stack, kRebuildRemedy);
}

PropertyListHandle MakeFileAccess() {
  PropertyListHandle fapl(H5Pcreate(H5P_FILE_ACCESS));
  MC_CHECK(fapl.valid()) << TakeErrorStack();
  // Closing the file closes everything in it, so Close() really writes the file.
  H5Pset_fclose_degree(fapl.get(), H5F_CLOSE_STRONG);
  // Lock as HDF5 does, but work on file systems without locks.
  H5Pset_file_locking(fapl.get(), true, true);
  return fapl;
}

PropertyListHandle MakeLinkCreate() {
  PropertyListHandle lcpl(H5Pcreate(H5P_LINK_CREATE));
  MC_CHECK(lcpl.valid()) << TakeErrorStack();
  H5Pset_create_intermediate_group(lcpl.get(), 1);
  H5Pset_char_encoding(lcpl.get(), H5T_CSET_UTF8);
  return lcpl;
}

PropertyListHandle MakeDatasetCreate() {
  PropertyListHandle dcpl(H5Pcreate(H5P_DATASET_CREATE));
  MC_CHECK(dcpl.valid()) << TakeErrorStack();
  // No modification times: the same inputs give the same bytes.
  H5Pset_obj_track_times(dcpl.get(), 0);
  return dcpl;
}

// A transfer property list whose conversion buffers fit `elements` values of
// text (vlen pointers): HDF5's default allocates and zeroes two 1 MiB
// buffers for every converting read or write, which cost the small stages
// more than the text itself (page faults on a fresh process).
PropertyListHandle TextTransfer(hsize_t elements) {
  PropertyListHandle dxpl(H5Pcreate(H5P_DATASET_XFER));
  MC_CHECK(dxpl.valid()) << TakeErrorStack();
  const size_t bytes = std::clamp<size_t>(elements * 2 * sizeof(hvl_t), 256, size_t{1} << 20);
  H5Pset_buffer(dxpl.get(), bytes, nullptr, nullptr);
  return dxpl;
}

DatatypeHandle VariableUtf8Type() {
  DatatypeHandle type(H5Tcopy(H5T_C_S1));
  MC_CHECK(type.valid()) << TakeErrorStack();
  H5Tset_size(type.get(), H5T_VARIABLE);
  H5Tset_cset(type.get(), H5T_CSET_UTF8);
  return type;
}

hsize_t Product(const Dims& dims, size_t from = 0) {
  hsize_t product = 1;
  for (size_t i = from; i < dims.size(); ++i) product *= dims[i];
  return product;
}

bool Fits(hid_t stored, const NumberType& wanted) {
  H5T_class_t type_class = H5Tget_class(stored);
  size_t size = H5Tget_size(stored);
  switch (wanted.kind) {
    case NumberKind::kFloat:
      return type_class == H5T_FLOAT;
    case NumberKind::kSigned:
      if (type_class != H5T_INTEGER) return false;
      return H5Tget_sign(stored) == H5T_SGN_2 ? size <= wanted.size : size < wanted.size;
    case NumberKind::kUnsigned:
      return type_class == H5T_INTEGER && H5Tget_sign(stored) == H5T_SGN_NONE &&
             size <= wanted.size;
  }
  return false;
}

std::vector<std::string> ReadStringValues(hid_t type, hid_t space,
                                          const std::function<herr_t(hid_t, void*)>& read,
                                          const std::string& file, const std::string& place) {
  if (H5Tget_class(type) != H5T_STRING) {
    throw InputError(file, place,
                     "holds " + DescribeDatatype(type) + " values, but text is expected",
                     kRebuildRemedy);
  }
  hssize_t count = H5Sget_simple_extent_npoints(space);
  if (count < 0) ThrowWithStack(file, place, "cannot read the extent");
  std::vector<std::string> strings(static_cast<size_t>(count));
  if (count == 0) return strings;
  DatatypeHandle memory(H5Tcopy(H5T_C_S1));
  H5Tset_cset(memory.get(), H5Tget_cset(type));
  if (H5Tis_variable_str(type) > 0) {
    H5Tset_size(memory.get(), H5T_VARIABLE);
    std::vector<char*> pointers(strings.size(), nullptr);
    if (read(memory.get(), pointers.data()) < 0) {
      ThrowWithStack(file, place, "cannot read the text", kRebuildRemedy);
    }
    for (size_t i = 0; i < strings.size(); ++i) {
      if (pointers[i] != nullptr) strings[i] = pointers[i];
    }
    H5Dvlen_reclaim(memory.get(), space, H5P_DEFAULT, pointers.data());
  } else {
    size_t size = H5Tget_size(type);
    H5T_str_t pad = H5Tget_strpad(type);
    H5Tset_size(memory.get(), size);
    H5Tset_strpad(memory.get(), pad);
    std::vector<char> buffer(size * strings.size());
    if (read(memory.get(), buffer.data()) < 0) {
      ThrowWithStack(file, place, "cannot read the text", kRebuildRemedy);
    }
    for (size_t i = 0; i < strings.size(); ++i) {
      std::string text(buffer.data() + i * size, size);
      size_t end = text.find('\0');
      if (end != std::string::npos) text.resize(end);
      if (pad == H5T_STR_SPACEPAD) {
        while (!text.empty() && text.back() == ' ') text.pop_back();
      }
      strings[i] = std::move(text);
    }
  }
  return strings;
}

// Writes pointers to NUL-terminated copies of `strings` with a vlen type.
std::vector<const char*> Pointers(const std::vector<std::string>& strings) {
  std::vector<const char*> pointers;
  pointers.reserve(strings.size());
  for (const std::string& text : strings) {
    MC_CHECK(text.find('\0') == std::string::npos) << "HDF5 text cannot hold a NUL character";
    pointers.push_back(text.c_str());
  }
  return pointers;
}

std::atomic<uint64_t> g_memory_file_counter{0};

std::string OpenFailureProblem(const std::string& stack, std::string* remedy) {
  if (stack.find("truncated") != std::string::npos) {
    *remedy =
        "the file ends before the data it describes (an interrupted copy, a full disk or a "
        "killed writer); copy it again or rebuild it";
    return "the file is truncated";
  }
  if (stack.find("already open") != std::string::npos) {
    *remedy = "close the other handle of this file in this program first";
    return "the file is already open here in another mode (" + stack + ")";
  }
  if (stack.find("lock") != std::string::npos) {
    *remedy = "another program has the file open for writing; wait for it to finish";
    return "the file is locked (" + stack + ")";
  }
  *remedy = "the file is damaged; copy it again or rebuild it";
  return "cannot open the HDF5 file (HDF5: " + stack + ")";
}

}  // namespace

hid_t NativeTypeId(const NumberType& type) {
  switch (type.kind) {
    case NumberKind::kFloat:
      return type.size == 8 ? H5T_NATIVE_DOUBLE : H5T_NATIVE_FLOAT;
    case NumberKind::kSigned:
      switch (type.size) {
        case 1:
          return H5T_NATIVE_INT8;
        case 2:
          return H5T_NATIVE_INT16;
        case 4:
          return H5T_NATIVE_INT32;
        default:
          return H5T_NATIVE_INT64;
      }
    case NumberKind::kUnsigned:
      switch (type.size) {
        case 1:
          return H5T_NATIVE_UINT8;
        case 2:
          return H5T_NATIVE_UINT16;
        case 4:
          return H5T_NATIVE_UINT32;
        default:
          return H5T_NATIVE_UINT64;
      }
  }
  return H5I_INVALID_HID;
}

std::string DescribeNumberType(const NumberType& type) {
  std::string bits = std::to_string(type.size * 8) + "-bit ";
  switch (type.kind) {
    case NumberKind::kFloat:
      return bits + "floating-point";
    case NumberKind::kSigned:
      return bits + "signed integer";
    case NumberKind::kUnsigned:
      return bits + "unsigned integer";
  }
  return "?";
}

std::string DescribeDatatype(hid_t type) {
  switch (H5Tget_class(type)) {
    case H5T_INTEGER:
      return DescribeNumberType(
          {H5Tget_sign(type) == H5T_SGN_NONE ? NumberKind::kUnsigned : NumberKind::kSigned,
           H5Tget_size(type)});
    case H5T_FLOAT:
      return DescribeNumberType({NumberKind::kFloat, H5Tget_size(type)});
    case H5T_STRING:
      return "text";
    case H5T_COMPOUND:
      return "compound";
    case H5T_ENUM:
      return "enumeration";
    case H5T_ARRAY:
      return "array";
    case H5T_VLEN:
      return "variable-length sequence";
    case H5T_BITFIELD:
      return "bitfield";
    case H5T_OPAQUE:
      return "opaque";
    case H5T_REFERENCE:
      return "reference";
    case H5T_TIME:
      return "time";
    default:
      return "unknown";
  }
}

std::string ShapeText(const std::vector<int64_t>& dims) {
  if (dims.empty()) return "[] (a scalar)";
  std::string text = "[";
  for (size_t i = 0; i < dims.size(); ++i) {
    if (i > 0) text += ", ";
    text += dims[i] < 0 ? "*" : std::to_string(dims[i]);
  }
  return text + "]";
}

std::string ShapeText(const Dims& dims) {
  std::vector<int64_t> signed_dims(dims.begin(), dims.end());
  return ShapeText(signed_dims);
}

// ---------------------------------------------------------------------------
// Dataset

Dims Dataset::dims() const {
  SilenceErrorPrinting();  // per thread; the caller's thread may be new
  DataspaceHandle space(H5Dget_space(id()));
  if (!space) ThrowWithStack(file_name_, path_, "cannot read the dataset's extent", kRebuildRemedy);
  int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 0)
    ThrowWithStack(file_name_, path_, "cannot read the dataset's extent", kRebuildRemedy);
  Dims result(static_cast<size_t>(rank));
  if (rank > 0) H5Sget_simple_extent_dims(space.get(), result.data(), nullptr);
  return result;
}

size_t Dataset::ElementCount() const {
  SilenceErrorPrinting();  // per thread; the caller's thread may be new
  DataspaceHandle space(H5Dget_space(id()));
  hssize_t count = space ? H5Sget_simple_extent_npoints(space.get()) : -1;
  if (count < 0)
    ThrowWithStack(file_name_, path_, "cannot read the dataset's extent", kRebuildRemedy);
  return static_cast<size_t>(count);
}

size_t Dataset::RowElementCount() const {
  Dims extent = dims();
  MC_CHECK(!extent.empty()) << path_ << " is a scalar dataset; it has no rows";
  return Product(extent, 1);
}

DatatypeHandle Dataset::StoredType() const {
  SilenceErrorPrinting();  // per thread; the caller's thread may be new
  DatatypeHandle type(H5Dget_type(id()));
  if (!type) ThrowWithStack(file_name_, path_, "cannot read the dataset's type", kRebuildRemedy);
  return type;
}

Dims Dataset::ChunkDims() const { return Layout().chunk; }

void Dataset::CheckType(const NumberType& type) const {
  DatatypeHandle stored = StoredType();
  if (!Fits(stored.get(), type)) {
    throw InputError(file_name_, path_,
                     "holds " + DescribeDatatype(stored.get()) + " values, but " +
                         DescribeNumberType(type) + " values are expected",
                     kRebuildRemedy);
  }
}

void Dataset::CheckDims(const std::vector<int64_t>& expected) const {
  Dims extent = dims();
  bool fits = extent.size() == expected.size();
  for (size_t i = 0; fits && i < extent.size(); ++i) {
    fits = expected[i] < 0 || extent[i] == static_cast<hsize_t>(expected[i]);
  }
  if (!fits) {
    throw InputError(
        file_name_, path_,
        "has shape " + ShapeText(extent) + " but " + ShapeText(expected) + " is expected",
        kRebuildRemedy);
  }
}

void Dataset::WriteRaw(const NumberType& type, const void* values, size_t count) {
  SilenceErrorPrinting();  // per thread; the caller's thread may be new
  MC_CHECK(count == ElementCount())
      << path_ << ": " << count << " values for shape " << ShapeText(dims());
  if (count == 0) return;
  if (WriteBulkChunks(id(), NativeTypeId(type), values, count, deflate_below_ratio_)) return;
  H5Eclear2(H5E_DEFAULT);  // what the fast path met; H5Dwrite reports for itself
  if (H5Dwrite(id(), NativeTypeId(type), H5S_ALL, H5S_ALL, H5P_DEFAULT, values) < 0) {
    ThrowWithStack(file_name_, path_, "cannot write the dataset", "check free disk space");
  }
}

void Dataset::ReadRaw(const NumberType& type, void* values, size_t count) const {
  SilenceErrorPrinting();  // per thread; the caller's thread may be new
  CheckType(type);
  MC_CHECK(count == ElementCount())
      << path_ << ": " << count << " values for shape " << ShapeText(dims());
  if (count == 0) return;
  if (ReadBulkChunks(id(), NativeTypeId(type), values, count)) return;
  H5Eclear2(H5E_DEFAULT);  // what the fast path met; H5Dread reports for itself
  if (H5Dread(id(), NativeTypeId(type), H5S_ALL, H5S_ALL, H5P_DEFAULT, values) < 0) {
    ThrowReadError(id(), file_name_, path_, "cannot read the dataset");
  }
}

void Dataset::ReadRowsRaw(const NumberType& type, hsize_t first, hsize_t count, void* out) const {
  SilenceErrorPrinting();  // per thread; the caller's thread may be new
  CheckType(type);
  Dims extent = dims();
  MC_CHECK(!extent.empty() && first + count <= extent[0])
      << path_ << ": rows [" << first << ", " << first + count << ") of " << ShapeText(extent);
  if (count == 0 || Product(extent, 1) == 0) return;
  DataspaceHandle file_space(H5Dget_space(id()));
  Dims start(extent.size(), 0);
  Dims block = extent;
  start[0] = first;
  block[0] = count;
  if (H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start.data(), nullptr, block.data(),
                          nullptr) < 0) {
    ThrowWithStack(file_name_, path_, "cannot select rows");
  }
  DataspaceHandle memory_space(
      H5Screate_simple(static_cast<int>(block.size()), block.data(), nullptr));
  if (H5Dread(id(), NativeTypeId(type), memory_space.get(), file_space.get(), H5P_DEFAULT, out) <
      0) {
    ThrowReadError(
        id(), file_name_, path_,
        "cannot read rows " + std::to_string(first) + " to " + std::to_string(first + count - 1));
  }
}

void Dataset::AppendRaw(const NumberType& type, const void* values, size_t count) {
  SilenceErrorPrinting();  // per thread; the caller's thread may be new
  size_t row_count = RowElementCount();
  MC_CHECK(row_count > 0 && count % row_count == 0)
      << path_ << ": " << count << " values are not whole rows of " << row_count;
  if (count == 0) return;
  Dims extent = dims();
  hsize_t first = extent[0];
  hsize_t rows = count / row_count;
  Resize(first + rows);
  extent[0] = first + rows;
  DataspaceHandle file_space(H5Dget_space(id()));
  Dims start(extent.size(), 0);
  Dims block = extent;
  start[0] = first;
  block[0] = rows;
  H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start.data(), nullptr, block.data(),
                      nullptr);
  DataspaceHandle memory_space(
      H5Screate_simple(static_cast<int>(block.size()), block.data(), nullptr));
  if (H5Dwrite(id(), NativeTypeId(type), memory_space.get(), file_space.get(), H5P_DEFAULT,
               values) < 0) {
    ThrowWithStack(file_name_, path_, "cannot append to the dataset", "check free disk space");
  }
}

void Dataset::Resize(hsize_t rows) {
  SilenceErrorPrinting();  // per thread; the caller's thread may be new
  Dims extent = dims();
  MC_CHECK(!extent.empty()) << path_ << " is a scalar dataset";
  extent[0] = rows;
  if (H5Dset_extent(id(), extent.data()) < 0) {
    ThrowWithStack(file_name_, path_, "cannot extend the dataset", "check free disk space");
  }
}

void Dataset::WriteChunk(const Dims& offset, const void* bytes, size_t size, uint32_t filter_mask) {
  SilenceErrorPrinting();  // per thread; the caller's thread may be new
  MC_CHECK(offset.size() == dims().size()) << path_ << ": chunk offset of the wrong rank";
  if (H5Dwrite_chunk(id(), H5P_DEFAULT, filter_mask, offset.data(), size, bytes) < 0) {
    ThrowWithStack(file_name_, path_, "cannot write the chunk at " + ShapeText(offset),
                   "check free disk space");
  }
}

std::optional<ChunkInfo> Dataset::ChunkAt(const Dims& offset) const {
  SilenceErrorPrinting();  // per thread; the caller's thread may be new
  ChunkInfo info;
  if (H5Dget_chunk_info_by_coord(id(), offset.data(), &info.filter_mask, &info.address,
                                 &info.size) < 0) {
    ThrowWithStack(file_name_, path_, "cannot locate the chunk at " + ShapeText(offset),
                   kRebuildRemedy);
  }
  if (info.address == HADDR_UNDEF) return std::nullopt;
  return info;
}

bool Dataset::ReadChunk(const Dims& offset, std::vector<uint8_t>* bytes,
                        uint32_t* filter_mask) const {
  const std::optional<ChunkInfo> info = ChunkAt(offset);
  if (!info.has_value()) return false;
  bytes->resize(static_cast<size_t>(info->size));
  uint32_t mask = 0;
  if (H5Dread_chunk(id(), H5P_DEFAULT, offset.data(), &mask, bytes->data()) < 0) {
    ThrowWithStack(file_name_, path_, "cannot read the chunk at " + ShapeText(offset),
                   kRebuildRemedy);
  }
  *filter_mask = mask;
  return true;
}

std::vector<int> Dataset::FilterIds() const { return Layout().filter_ids; }

Dataset::ChunkLayout Dataset::Layout() const {
  ChunkLayout layout;
  PropertyListHandle dcpl(H5Dget_create_plist(id()));
  if (!dcpl) return layout;
  if (H5Pget_layout(dcpl.get()) == H5D_CHUNKED) {
    layout.chunk.resize(dims().size());
    H5Pget_chunk(dcpl.get(), static_cast<int>(layout.chunk.size()), layout.chunk.data());
  }
  const int count = H5Pget_nfilters(dcpl.get());
  for (int i = 0; i < count; ++i) {
    unsigned flags = 0, config = 0;
    size_t values = 0;
    layout.filter_ids.push_back(static_cast<int>(H5Pget_filter2(
        dcpl.get(), static_cast<unsigned>(i), &flags, &values, nullptr, 0, nullptr, &config)));
  }
  return layout;
}

// ---------------------------------------------------------------------------
// File

File File::Open(const std::string& path, Mode mode) {
  SilenceErrorPrinting();
  if (IsStdStreamPath(path)) {
    if (mode != Mode::kReadOnly) {
      throw UsageError("'-' (stdin) can only be read; give the path of a file to modify");
    }
    std::span<const uint8_t> bytes = StdinBytes();
    try {
      return OpenFromMemory(bytes, "stdin");
    } catch (const InputError& e) {
      throw InputError("stdin", "",
                       "empty or truncated input (" + std::to_string(bytes.size()) +
                           " bytes arrived, not a whole HDF5 file: " + e.problem() + ")",
                       "the stage before this one probably failed (its message is above); "
                       "check it, or give a file path");
    }
  }
  std::error_code error;
  if (!std::filesystem::exists(path, error)) {
    throw InputError(path, "", "the file does not exist", "check the path");
  }
  if (std::filesystem::is_directory(path, error)) {
    throw InputError(path, "", "is a directory, not a file", "give the path of an .h5 file");
  }
  int fd = ::open(path.c_str(), mode == Mode::kReadOnly ? O_RDONLY : O_RDWR);
  if (fd < 0) {
    int code = errno;
    throw InputError(path, "", std::string("cannot open the file: ") + std::strerror(code),
                     code == EACCES ? "check the file's permissions" : "");
  }
  uint64_t size = std::filesystem::file_size(path, error);
  bool signed_file = !error && HasSignature(size, [fd](uint64_t offset, unsigned char* bytes) {
    return ::pread(fd, bytes, 8, static_cast<off_t>(offset)) == 8;
  });
  ::close(fd);
  if (!signed_file) {
    throw InputError(path, "", "is not an HDF5 file (no HDF5 signature)",
                     "give a file written by this toolchain (an .h5 stage file)");
  }
  PropertyListHandle fapl = MakeFileAccess();
  hid_t id =
      H5Fopen(path.c_str(), mode == Mode::kReadOnly ? H5F_ACC_RDONLY : H5F_ACC_RDWR, fapl.get());
  if (id < 0) {
    std::string remedy;
    std::string problem = OpenFailureProblem(TakeErrorStack(), &remedy);
    throw InputError(path, "", problem, remedy);
  }
  return File(FileHandle(id), path, false);
}

File File::Create(const std::string& path, const std::string& display_name) {
  SilenceErrorPrinting();
  std::string name = display_name.empty() ? path : display_name;
  PropertyListHandle fapl = MakeFileAccess();
  hid_t id = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get());
  if (id < 0) {
    std::string stack = TakeErrorStack();
    std::filesystem::path parent = std::filesystem::path(path).parent_path();
    if (parent.empty()) parent = ".";
    std::error_code error;
    if (!std::filesystem::is_directory(parent, error)) {
      throw InputError(name, "", "the directory '" + parent.string() + "' does not exist",
                       "create it first or choose another output path");
    }
    if (::access(parent.c_str(), W_OK | X_OK) != 0) {
      throw InputError(name, "", "cannot create the file: permission denied",
                       "check the permissions of '" + parent.string() + "'");
    }
    throw InputError(name, "", "cannot create the file (HDF5: " + stack + ")",
                     "check the path, its permissions and free disk space");
  }
  return File(FileHandle(id), name, false);
}

File File::OpenFromMemory(std::span<const uint8_t> bytes, const std::string& name) {
  SilenceErrorPrinting();
  bool signed_image = HasSignature(bytes.size(), [&bytes](uint64_t offset, unsigned char* out) {
    std::memcpy(out, bytes.data() + offset, 8);
    return true;
  });
  if (!signed_image) {
    throw InputError(name, "", "is not an HDF5 file (no HDF5 signature)",
                     "give the bytes of a file written by this toolchain");
  }
  if (const std::optional<DamagedPlace> damaged = FindDamagedGlobalHeap(bytes)) {
    throw InputError(name, "byte " + std::to_string(damaged->byte),
                     "damaged HDF5 file: " + damaged->problem,
                     "the file is damaged; write it again");
  }
  PropertyListHandle fapl = MakeFileAccess();
  H5Pset_fapl_core(fapl.get(), 1 << 20, false);
  if (H5Pset_file_image(fapl.get(), const_cast<uint8_t*>(bytes.data()), bytes.size()) < 0) {
    ThrowWithStack(name, "", "cannot take the file image");
  }
  // A unique internal name: the core driver treats equal names as one file.
  std::string internal_name = "mc-memory-image-" + std::to_string(++g_memory_file_counter);
  hid_t id = H5Fopen(internal_name.c_str(), H5F_ACC_RDONLY, fapl.get());
  if (id < 0) {
    std::string remedy;
    std::string problem = OpenFailureProblem(TakeErrorStack(), &remedy);
    throw InputError(name, "", problem, remedy);
  }
  return File(FileHandle(id), name, true);
}

File File::CreateInMemory(const std::string& name) {
  SilenceErrorPrinting();
  PropertyListHandle fapl = MakeFileAccess();
  H5Pset_fapl_core(fapl.get(), 1 << 20, false);
  std::string internal_name = "mc-memory-file-" + std::to_string(++g_memory_file_counter);
  hid_t id = H5Fcreate(internal_name.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get());
  if (id < 0) ThrowWithStack(name, "", "cannot create a file in memory");
  return File(FileHandle(id), name, true);
}

std::vector<uint8_t> File::ToBytes() const {
  SilenceErrorPrinting();  // per thread; the caller's thread may be new
  MC_CHECK(is_open()) << "ToBytes of a closed file";
  if (H5Fflush(id(), H5F_SCOPE_GLOBAL) < 0) ThrowWithStack(name_, "", "cannot flush the file");
  ssize_t size = H5Fget_file_image(id(), nullptr, 0);
  if (size < 0) ThrowWithStack(name_, "", "cannot take the file's image");
  std::vector<uint8_t> bytes(static_cast<size_t>(size));
  if (H5Fget_file_image(id(), bytes.data(), bytes.size()) < 0) {
    ThrowWithStack(name_, "", "cannot take the file's image");
  }
  return bytes;
}

void File::Flush() {
  SilenceErrorPrinting();  // per thread; the caller's thread may be new
  MC_CHECK(is_open()) << "Flush of a closed file";
  if (H5Fflush(id(), H5F_SCOPE_GLOBAL) < 0) {
    ThrowWithStack(name_, "", "cannot write the file", "check free disk space");
  }
}

void File::Sync() {
  Flush();
  if (in_memory_) return;
  void* handle = nullptr;
  if (H5Fget_vfd_handle(id(), H5P_DEFAULT, &handle) < 0 || handle == nullptr) {
    ThrowWithStack(name_, "", "cannot reach the file's descriptor");
  }
  if (::fdatasync(*static_cast<int*>(handle)) != 0) {
    int code = errno;
    throw InputError(name_, "", std::string("cannot sync the file to disk: ") + std::strerror(code),
                     "check the disk");
  }
}

int File::ChunkReadDescriptor() const {
  SilenceErrorPrinting();  // per thread; the caller's thread may be new
  if (in_memory_ || !is_open()) return -1;
  PropertyListHandle create(H5Fget_create_plist(id()));
  hsize_t user_block = 0;
  if (!create || H5Pget_userblock(create.get(), &user_block) < 0 || user_block != 0) return -1;
  PropertyListHandle access(H5Fget_access_plist(id()));
  if (!access || H5Pget_driver(access.get()) != H5FD_SEC2) return -1;
  void* handle = nullptr;
  if (H5Fget_vfd_handle(id(), H5P_DEFAULT, &handle) < 0 || handle == nullptr) return -1;
  return *static_cast<int*>(handle);
}

void File::Close() {
  SilenceErrorPrinting();  // per thread; the caller's thread may be new
  if (!is_open()) return;
  hid_t id = handle_.Release();
  if (H5Fclose(id) < 0) {
    ThrowWithStack(name_, "", "cannot finish writing the file", "check free disk space");
  }
}

bool File::Exists(const std::string& path) const {
  SilenceErrorPrinting();  // per thread; the caller's thread may be new
  MC_CHECK(!path.empty() && path[0] == '/') << "HDF5 paths here are absolute: '" << path << "'";
  if (path == "/") return true;
  size_t position = 1;
  while (true) {
    size_t next = path.find('/', position);
    std::string prefix = path.substr(0, next);
    if (H5Lexists(id(), prefix.c_str(), H5P_DEFAULT) <= 0) {
      TakeErrorStack();
      return false;
    }
    if (next == std::string::npos || next + 1 == path.size()) break;
    position = next + 1;
  }
  htri_t exists = H5Oexists_by_name(id(), path.c_str(), H5P_DEFAULT);
  if (exists < 0) TakeErrorStack();
  return exists > 0;
}

namespace {
H5I_type_t ObjectType(hid_t file, const std::string& path) {
  ObjectHandle object(H5Oopen(file, path.c_str(), H5P_DEFAULT));
  if (!object) {
    TakeErrorStack();
    return H5I_BADID;
  }
  return H5Iget_type(object.get());
}
}  // namespace

bool File::IsGroup(const std::string& path) const {
  return Exists(path) && ObjectType(id(), path) == H5I_GROUP;
}

bool File::IsDataset(const std::string& path) const {
  return Exists(path) && ObjectType(id(), path) == H5I_DATASET;
}

void File::CreateGroup(const std::string& path) {
  if (Exists(path)) {
    if (IsGroup(path)) return;
    throw InputError(name_, path, "exists but is not a group");
  }
  PropertyListHandle lcpl = MakeLinkCreate();
  GroupHandle group(H5Gcreate2(id(), path.c_str(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT));
  if (!group) ThrowWithStack(name_, path, "cannot create the group", "check free disk space");
}

std::vector<std::string> File::ListGroup(const std::string& path) const {
  if (!IsGroup(path)) throw InputError(name_, path, "the group is missing", kRebuildRemedy);
  H5G_info_t info;
  if (H5Gget_info_by_name(id(), path.c_str(), &info, H5P_DEFAULT) < 0) {
    ThrowWithStack(name_, path, "cannot list the group", kRebuildRemedy);
  }
  std::vector<std::string> names;
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    ssize_t length = H5Lget_name_by_idx(id(), path.c_str(), H5_INDEX_NAME, H5_ITER_INC, i, nullptr,
                                        0, H5P_DEFAULT);
    if (length < 0) ThrowWithStack(name_, path, "cannot list the group", kRebuildRemedy);
    std::string link(static_cast<size_t>(length) + 1, '\0');
    H5Lget_name_by_idx(id(), path.c_str(), H5_INDEX_NAME, H5_ITER_INC, i, link.data(), link.size(),
                       H5P_DEFAULT);
    link.resize(static_cast<size_t>(length));
    names.push_back(std::move(link));
  }
  return names;
}

void File::Delete(const std::string& path) {
  if (H5Ldelete(id(), path.c_str(), H5P_DEFAULT) < 0) {
    ThrowWithStack(name_, path, "cannot delete the object");
  }
}

void File::CopyObject(const std::string& path, File& destination,
                      const std::string& destination_path) const {
  PropertyListHandle lcpl = MakeLinkCreate();
  if (H5Ocopy(id(), path.c_str(), destination.id(), destination_path.c_str(), H5P_DEFAULT,
              lcpl.get()) < 0) {
    ThrowWithStack(name_, path, "cannot copy to " + destination.name() + ":" + destination_path,
                   "check free disk space");
  }
}

namespace {
herr_t CollectAttributeName(hid_t, const char* name, const H5A_info_t*, void* data) {
  static_cast<std::vector<std::string>*>(data)->push_back(name);
  return 0;
}
}  // namespace

void File::CopyAttributes(const std::string& path, File& destination,
                          const std::string& destination_path) const {
  SilenceErrorPrinting();  // per thread; the caller's thread may be new
  ObjectHandle object(H5Oopen(id(), path.c_str(), H5P_DEFAULT));
  if (!object) ThrowWithStack(name_, path, "cannot open the object", kRebuildRemedy);
  ObjectHandle target(H5Oopen(destination.id(), destination_path.c_str(), H5P_DEFAULT));
  if (!target) ThrowWithStack(destination.name(), destination_path, "cannot open the object");
  std::vector<std::string> names;
  if (H5Aiterate2(object.get(), H5_INDEX_NAME, H5_ITER_INC, nullptr, CollectAttributeName, &names) <
      0) {
    ThrowWithStack(name_, path, "cannot list the attributes", kRebuildRemedy);
  }
  for (const std::string& attribute_name : names) {
    std::string place = AttributePlace(path, attribute_name);
    AttributeHandle attribute(H5Aopen(object.get(), attribute_name.c_str(), H5P_DEFAULT));
    DatatypeHandle type(attribute ? H5Aget_type(attribute.get()) : H5I_INVALID_HID);
    DataspaceHandle space(attribute ? H5Aget_space(attribute.get()) : H5I_INVALID_HID);
    DatatypeHandle memory(type ? H5Tget_native_type(type.get(), H5T_DIR_ASCEND) : H5I_INVALID_HID);
    if (!memory || !space)
      ThrowWithStack(name_, place, "cannot open the attribute", kRebuildRemedy);
    hssize_t count = H5Sget_simple_extent_npoints(space.get());
    std::vector<unsigned char> buffer(std::max<size_t>(1, H5Tget_size(memory.get()) * count));
    if (count > 0 && H5Aread(attribute.get(), memory.get(), buffer.data()) < 0) {
      ThrowWithStack(name_, place, "cannot read the attribute", kRebuildRemedy);
    }
    if (H5Aexists(target.get(), attribute_name.c_str()) > 0) {
      H5Adelete(target.get(), attribute_name.c_str());
    }
    AttributeHandle copy(H5Acreate2(target.get(), attribute_name.c_str(), type.get(), space.get(),
                                    H5P_DEFAULT, H5P_DEFAULT));
    bool written =
        copy.valid() && (count == 0 || H5Awrite(copy.get(), memory.get(), buffer.data()) >= 0);
    if (count > 0) H5Dvlen_reclaim(memory.get(), space.get(), H5P_DEFAULT, buffer.data());
    if (!written) {
      ThrowWithStack(destination.name(), AttributePlace(destination_path, attribute_name),
                     "cannot write the attribute", "check free disk space");
    }
  }
}

Dataset File::CreateDataset(const std::string& path, const NumberType& type, const Dims& dims,
                            const DatasetOptions& options) {
  SilenceErrorPrinting();  // per thread; the caller's thread may be new
  MC_CHECK(dims.size() >= 1 && dims.size() <= 3)
      << path << ": rank " << dims.size() << " (1 to 3 are supported)";
  int rank = static_cast<int>(dims.size());
  Dims max_dims = dims;
  if (options.extendible) max_dims[0] = H5S_UNLIMITED;
  DataspaceHandle space(H5Screate_simple(rank, dims.data(), max_dims.data()));
  PropertyListHandle dcpl = MakeDatasetCreate();
  bool empty = Product(dims) == 0;
  bool chunked =
      options.extendible || (!empty && (options.deflate_level > 0 || !options.chunk.empty()));
  if (chunked) {
    Dims chunk = options.chunk;
    if (chunk.empty()) {
      chunk = dims;
      hsize_t row_bytes = type.size * Product(dims, 1);
      MC_CHECK(row_bytes > 0) << path << ": an extendible dataset needs rows of nonzero size";
      hsize_t rows = std::max<hsize_t>(1, (hsize_t{1} << 20) / row_bytes);
      if (!options.extendible) rows = std::min(rows, dims[0]);
      chunk[0] = rows;
    }
    MC_CHECK(chunk.size() == dims.size()) << path << ": chunk rank " << chunk.size();
    if (H5Pset_chunk(dcpl.get(), rank, chunk.data()) < 0) {
      ThrowWithStack(name_, path, "invalid chunk shape " + ShapeText(chunk));
    }
    if (options.deflate_level > 0) {
      if (options.shuffle && type.size > 1) H5Pset_shuffle(dcpl.get());
      H5Pset_deflate(dcpl.get(), static_cast<unsigned>(std::min(options.deflate_level, 9)));
    }
  }
  PropertyListHandle lcpl = MakeLinkCreate();
  DatasetHandle dataset(H5Dcreate2(id(), path.c_str(), NativeTypeId(type), space.get(), lcpl.get(),
                                   dcpl.get(), H5P_DEFAULT));
  if (!dataset) {
    ThrowWithStack(name_, path, "cannot create the dataset",
                   "check free disk space and that nothing else has this path");
  }
  Dataset created(std::move(dataset), name_, path);
  created.deflate_below_ratio_ = options.deflate_below_ratio;
  return created;
}

Dataset File::OpenDataset(const std::string& path) const {
  SilenceErrorPrinting();  // per thread; the caller's thread may be new
  MC_CHECK(!path.empty() && path[0] == '/') << "HDF5 paths here are absolute: '" << path << "'";
  // H5Dopen2 first: the checks that say what is wrong (an H5Lexists per path
  // component, H5Oopen) cost ~2.4x the open itself (a frames file's open is
  // ~20 of them, serial before mc-centroid's workers start), so they run
  // only when it fails, and give the same errors as before.
  DatasetHandle dataset(H5Dopen2(id(), path.c_str(), H5P_DEFAULT));
  if (dataset) return Dataset(std::move(dataset), name_, path);
  const std::string stack = TakeErrorStack();
  if (!Exists(path)) throw InputError(name_, path, "the dataset is missing", kRebuildRemedy);
  if (ObjectType(id(), path) != H5I_DATASET) {
    throw InputError(name_, path, "is not a dataset", kRebuildRemedy);
  }
  throw InputError(name_, path,
                   stack.empty() ? std::string("cannot open the dataset")
                                 : "cannot open the dataset (HDF5: " + stack + ")",
                   kRebuildRemedy);
}

void File::WriteString(const std::string& path, std::string_view text) {
  SilenceErrorPrinting();  // per thread; the caller's thread may be new
  std::vector<std::string> one{std::string(text)};
  std::vector<const char*> pointers = Pointers(one);
  DataspaceHandle space(H5Screate(H5S_SCALAR));
  DatatypeHandle type = VariableUtf8Type();
  PropertyListHandle lcpl = MakeLinkCreate();
  PropertyListHandle dcpl = MakeDatasetCreate();
  DatasetHandle dataset(
      H5Dcreate2(id(), path.c_str(), type.get(), space.get(), lcpl.get(), dcpl.get(), H5P_DEFAULT));
  if (!dataset || H5Dwrite(dataset.get(), type.get(), H5S_ALL, H5S_ALL, TextTransfer(1).get(),
                           pointers.data()) < 0) {
    ThrowWithStack(name_, path, "cannot write the text", "check free disk space");
  }
}

void File::WriteStringList(const std::string& path, const std::vector<std::string>& strings) {
  SilenceErrorPrinting();  // per thread; the caller's thread may be new
  std::vector<const char*> pointers = Pointers(strings);
  hsize_t count = strings.size();
  DataspaceHandle space(H5Screate_simple(1, &count, nullptr));
  DatatypeHandle type = VariableUtf8Type();
  PropertyListHandle lcpl = MakeLinkCreate();
  PropertyListHandle dcpl = MakeDatasetCreate();
  DatasetHandle dataset(
      H5Dcreate2(id(), path.c_str(), type.get(), space.get(), lcpl.get(), dcpl.get(), H5P_DEFAULT));
  bool written =
      dataset.valid() && (count == 0 || H5Dwrite(dataset.get(), type.get(), H5S_ALL, H5S_ALL,
                                                 TextTransfer(count).get(), pointers.data()) >= 0);
  if (!written) ThrowWithStack(name_, path, "cannot write the text list", "check free disk space");
}

std::string File::ReadString(const std::string& path) const {
  Dataset dataset = OpenDataset(path);
  DatatypeHandle type = dataset.StoredType();
  DataspaceHandle space(H5Dget_space(dataset.id()));
  if (H5Sget_simple_extent_type(space.get()) != H5S_SCALAR) {
    throw InputError(
        name_, path,
        "has shape " + ShapeText(dataset.dims()) + " but one text (a scalar) is expected",
        kRebuildRemedy);
  }
  hid_t id = dataset.id();
  try {
    return ReadStringValues(
        type.get(), space.get(),
        [id](hid_t memory, void* buffer) {
          return H5Dread(id, memory, H5S_ALL, H5S_ALL, TextTransfer(1).get(), buffer);
        },
        name_, path)[0];
  } catch (const InputError&) {
    RequireFilters(id, name_, path);  // a missing filter is the better message
    throw;
  }
}

std::vector<std::string> File::ReadStringList(const std::string& path) const {
  Dataset dataset = OpenDataset(path);
  DatatypeHandle type = dataset.StoredType();
  DataspaceHandle space(H5Dget_space(dataset.id()));
  H5S_class_t space_class = H5Sget_simple_extent_type(space.get());
  if (space_class == H5S_NULL) return {};
  if (space_class != H5S_SIMPLE || dataset.dims().size() != 1) {
    throw InputError(name_, path,
                     "has shape " + ShapeText(dataset.dims()) + " but a list of text is expected",
                     kRebuildRemedy);
  }
  hid_t id = dataset.id();
  const hsize_t count = dataset.ElementCount();
  try {
    return ReadStringValues(
        type.get(), space.get(),
        [id, count](hid_t memory, void* buffer) {
          return H5Dread(id, memory, H5S_ALL, H5S_ALL, TextTransfer(count).get(), buffer);
        },
        name_, path);
  } catch (const InputError&) {
    RequireFilters(id, name_, path);
    throw;
  }
}

std::string File::AttributePlace(const std::string& object_path, const std::string& name) const {
  if (object_path == "/") return "root attribute '" + name + "'";
  return "attribute '" + name + "' of " + object_path;
}

bool File::HasAttribute(const std::string& object_path, const std::string& name) const {
  SilenceErrorPrinting();  // per thread; the caller's thread may be new
  // No Exists() first (an H5Lexists per path component): H5Aexists_by_name
  // fails on a missing object, which is "no" as well.
  htri_t exists = H5Aexists_by_name(id(), object_path.c_str(), name.c_str(), H5P_DEFAULT);
  if (exists < 0) TakeErrorStack();
  return exists > 0;
}

void File::DeleteAttribute(const std::string& object_path, const std::string& name) {
  if (H5Adelete_by_name(id(), object_path.c_str(), name.c_str(), H5P_DEFAULT) < 0) {
    ThrowWithStack(name_, AttributePlace(object_path, name), "cannot delete the attribute");
  }
}

namespace {

AttributeHandle OpenAttribute(const File& file, const std::string& object_path,
                              const std::string& name, const std::string& place) {
  SilenceErrorPrinting();  // per thread; the caller's thread may be new
  // The open first, as in OpenDataset: asking H5Aexists_by_name before it
  // walked the object's path twice (a frames file's open reads ~30
  // attributes, serial before mc-centroid's workers start).
  AttributeHandle attribute(
      H5Aopen_by_name(file.id(), object_path.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT));
  if (attribute) return attribute;
  const std::string stack = TakeErrorStack();
  if (!file.HasAttribute(object_path, name)) {
    throw InputError(file.name(), place, "the attribute is missing", kRebuildRemedy);
  }
  ThrowWithTakenStack(file.name(), place, "cannot open the attribute", stack, kRebuildRemedy);
}

void CreateAttribute(File& file, const std::string& object_path, const std::string& name,
                     const std::string& place, hid_t type, hid_t space, const void* values,
                     bool write) {
  if (file.HasAttribute(object_path, name)) file.DeleteAttribute(object_path, name);
  AttributeHandle attribute(H5Acreate_by_name(file.id(), object_path.c_str(), name.c_str(), type,
                                              space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
  if (!attribute || (write && H5Awrite(attribute.get(), type, values) < 0)) {
    ThrowWithStack(file.name(), place, "cannot write the attribute", "check free disk space");
  }
}

}  // namespace

void File::WriteStringAttribute(const std::string& object_path, const std::string& name,
                                std::string_view value) {
  std::vector<std::string> one{std::string(value)};
  std::vector<const char*> pointers = Pointers(one);
  DataspaceHandle space(H5Screate(H5S_SCALAR));
  DatatypeHandle type = VariableUtf8Type();
  CreateAttribute(*this, object_path, name, AttributePlace(object_path, name), type.get(),
                  space.get(), pointers.data(), true);
}

void File::WriteStringListAttribute(const std::string& object_path, const std::string& name,
                                    const std::vector<std::string>& values) {
  std::vector<const char*> pointers = Pointers(values);
  hsize_t count = values.size();
  DataspaceHandle space(H5Screate_simple(1, &count, nullptr));
  DatatypeHandle type = VariableUtf8Type();
  CreateAttribute(*this, object_path, name, AttributePlace(object_path, name), type.get(),
                  space.get(), pointers.data(), count > 0);
}

std::string File::ReadStringAttribute(const std::string& object_path,
                                      const std::string& name) const {
  std::string place = AttributePlace(object_path, name);
  AttributeHandle attribute = OpenAttribute(*this, object_path, name, place);
  DatatypeHandle type(H5Aget_type(attribute.get()));
  DataspaceHandle space(H5Aget_space(attribute.get()));
  if (H5Sget_simple_extent_npoints(space.get()) != 1) {
    throw InputError(name_, place, "holds several values, but one text is expected",
                     kRebuildRemedy);
  }
  hid_t id = attribute.get();
  return ReadStringValues(
      type.get(), space.get(),
      [id](hid_t memory, void* buffer) { return H5Aread(id, memory, buffer); }, name_, place)[0];
}

std::vector<std::string> File::ReadStringListAttribute(const std::string& object_path,
                                                       const std::string& name) const {
  std::string place = AttributePlace(object_path, name);
  AttributeHandle attribute = OpenAttribute(*this, object_path, name, place);
  DatatypeHandle type(H5Aget_type(attribute.get()));
  DataspaceHandle space(H5Aget_space(attribute.get()));
  H5S_class_t space_class = H5Sget_simple_extent_type(space.get());
  if (space_class == H5S_NULL) return {};
  if (space_class == H5S_SIMPLE && H5Sget_simple_extent_ndims(space.get()) != 1) {
    throw InputError(name_, place, "is not a list (rank 1) of text", kRebuildRemedy);
  }
  hid_t id = attribute.get();
  return ReadStringValues(
      type.get(), space.get(),
      [id](hid_t memory, void* buffer) { return H5Aread(id, memory, buffer); }, name_, place);
}

void File::WriteNumberAttributeRaw(const std::string& object_path, const std::string& name,
                                   const NumberType& type, const void* values, size_t count,
                                   bool scalar) {
  MC_CHECK(!scalar || count == 1) << "a scalar attribute has one value";
  hsize_t extent = count;
  DataspaceHandle space(scalar ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &extent, nullptr));
  CreateAttribute(*this, object_path, name, AttributePlace(object_path, name), NativeTypeId(type),
                  space.get(), values, count > 0);
}

size_t File::NumberAttributeSize(const std::string& object_path, const std::string& name) const {
  std::string place = AttributePlace(object_path, name);
  AttributeHandle attribute = OpenAttribute(*this, object_path, name, place);
  DataspaceHandle space(H5Aget_space(attribute.get()));
  hssize_t count = H5Sget_simple_extent_npoints(space.get());
  if (count < 0) ThrowWithStack(name_, place, "cannot read the attribute's extent", kRebuildRemedy);
  return static_cast<size_t>(count);
}

void File::ReadNumberAttributeRaw(const std::string& object_path, const std::string& name,
                                  const NumberType& type, void* values, size_t count,
                                  bool scalar) const {
  std::string place = AttributePlace(object_path, name);
  AttributeHandle attribute = OpenAttribute(*this, object_path, name, place);
  DatatypeHandle stored(H5Aget_type(attribute.get()));
  DataspaceHandle space(H5Aget_space(attribute.get()));
  if (!Fits(stored.get(), type)) {
    throw InputError(name_, place,
                     "holds " + DescribeDatatype(stored.get()) + " values, but " +
                         DescribeNumberType(type) + " values are expected",
                     kRebuildRemedy);
  }
  hssize_t stored_count = H5Sget_simple_extent_npoints(space.get());
  if (scalar && stored_count != 1) {
    throw InputError(name_, place,
                     "holds " + std::to_string(stored_count) + " values, but one is expected",
                     kRebuildRemedy);
  }
  MC_CHECK(static_cast<size_t>(stored_count) == count) << place << ": buffer of " << count;
  if (count > 0 && H5Aread(attribute.get(), NativeTypeId(type), values) < 0) {
    ThrowWithStack(name_, place, "cannot read the attribute", kRebuildRemedy);
  }
}

}  // namespace mc::h5
