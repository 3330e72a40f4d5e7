#include "formats/hdf5/hdf5_file.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numeric>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "core/util/error.h"
#include "formats/hdf5/chunk_compression.h"
#include "formats/hdf5/hdf5_error.h"
#include "formats/hdf5/image_check.h"
#include "formats/hdf5/plugins.h"
#include "tests/support/expect_error.h"
#include "tests/support/refilter_dataset.h"
#include "tests/support/test_support.h"

namespace mc::h5 {
namespace {

using test::ExpectInputError;

template <typename T>
std::vector<T> Sequence(size_t count, double scale) {
  std::vector<T> values(count);
  for (size_t i = 0; i < count; ++i) values[i] = static_cast<T>(static_cast<double>(i) * scale);
  return values;
}

template <typename T>
void RoundTrip(File& file, const std::string& path, const Dims& dims, DatasetOptions options,
               double scale) {
  hsize_t count = 1;
  for (hsize_t d : dims) count *= d;
  std::vector<T> values = Sequence<T>(count, scale);
  file.WriteDataset<T>(path, values, dims, options);
  std::vector<int64_t> expected(dims.begin(), dims.end());
  Dims read_dims;
  EXPECT_EQ(file.ReadDataset<T>(path, expected, &read_dims), values) << path;
  EXPECT_EQ(read_dims, dims) << path;
}

TEST(Hdf5File, NumericRoundTripOfEveryTypeAndRank) {
  test::TempDir dir;
  std::string path = dir.File("numbers.h5");
  {
    File file = File::Create(path);
    DatasetOptions plain;
    DatasetOptions deflated;
    deflated.deflate_level = 4;
    DatasetOptions chunked;
    chunked.chunk = {2, 3};
    RoundTrip<double>(file, "/d1", {7}, plain, 0.25);
    RoundTrip<double>(file, "/g/d2", {4, 3}, deflated, -1.5);
    RoundTrip<float>(file, "/g/h/f3", {2, 3, 4}, plain, 0.5);
    RoundTrip<int64_t>(file, "/i64", {5, 2}, deflated, -1e12);
    RoundTrip<int32_t>(file, "/i32", {6, 3}, chunked, -1000);
    RoundTrip<uint8_t>(file, "/u8", {2, 2, 50}, deflated, 1);
    RoundTrip<uint16_t>(file, "/u16", {300}, plain, 200);
    RoundTrip<uint32_t>(file, "/u32", {3, 1, 2}, plain, 4e8);
    RoundTrip<double>(file, "/empty", {0, 3}, deflated, 1);
    file.Close();
  }
  File file = File::Open(path);
  EXPECT_TRUE(file.IsGroup("/g/h"));
  EXPECT_TRUE(file.IsDataset("/g/h/f3"));
  EXPECT_FALSE(file.Exists("/g/nothing"));
  EXPECT_FALSE(file.Exists("/nothing/deeper"));
  EXPECT_EQ(file.ReadDataset<float>("/g/h/f3", {2, 3, 4}), Sequence<float>(24, 0.5));
  EXPECT_EQ(file.OpenDataset("/i32").ChunkDims(), (Dims{2, 3}));
  EXPECT_TRUE(file.OpenDataset("/d1").ChunkDims().empty());
  EXPECT_EQ(file.ListGroup("/g"), (std::vector<std::string>{"d2", "h"}));
}

TEST(Hdf5File, NanAndInfinitySurvive) {
  File file = File::CreateInMemory();
  std::vector<double> values = {std::numeric_limits<double>::quiet_NaN(), 1.0,
                                std::numeric_limits<double>::infinity(), -0.0};
  file.WriteDataset<double>("/v", values, {4});
  std::vector<double> read = file.ReadDataset<double>("/v", {4});
  EXPECT_TRUE(std::isnan(read[0]));
  EXPECT_EQ(read[1], 1.0);
  EXPECT_TRUE(std::isinf(read[2]));
  EXPECT_TRUE(std::signbit(read[3]));
}

TEST(Hdf5File, ReadChecksShapeAndTypeAndNamesFileAndDataset) {
  test::TempDir dir;
  std::string path = dir.File("checks.h5");
  {
    File file = File::Create(path);
    file.WriteDataset<float>("/grp/values", std::vector<float>(6, 1.f), {2, 3});
    file.WriteDataset<int64_t>("/big", std::vector<int64_t>(3, 1), {3});
    file.WriteDataset<uint8_t>("/small", std::vector<uint8_t>(3, 7), {3});
    file.WriteString("/text", "hello");
    file.Close();
  }
  File file = File::Open(path);
  InputError shape = ExpectInputError([&] { file.ReadDataset<float>("/grp/values", {3, 2}); });
  EXPECT_EQ(shape.file(), path);
  EXPECT_EQ(shape.place(), "/grp/values");
  EXPECT_CONTAINS(shape.problem(), "has shape [2, 3] but [3, 2] is expected");

  InputError rank = ExpectInputError([&] { file.ReadDataset<float>("/grp/values", {6}); });
  EXPECT_CONTAINS(rank.problem(), "[6] is expected");

  EXPECT_EQ(file.ReadDataset<float>("/grp/values", {kAnyDim, 3}).size(), 6u);

  InputError type = ExpectInputError([&] { file.ReadDataset<int32_t>("/grp/values", {2, 3}); });
  EXPECT_EQ(type.place(), "/grp/values");
  EXPECT_CONTAINS(type.problem(),
                  "holds 32-bit floating-point values, but 32-bit signed integer values");

  // Narrowing integers is refused; widening is fine.
  InputError narrow = ExpectInputError([&] { file.ReadDataset<int32_t>("/big", {3}); });
  EXPECT_CONTAINS(narrow.problem(), "64-bit signed integer");
  EXPECT_EQ(file.ReadDataset<int32_t>("/small", {3}), (std::vector<int32_t>{7, 7, 7}));
  EXPECT_EQ(file.ReadDataset<double>("/grp/values", {2, 3}), std::vector<double>(6, 1.0));
  InputError sign = ExpectInputError([&] { file.ReadDataset<uint64_t>("/big", {3}); });
  EXPECT_CONTAINS(sign.problem(), "unsigned");

  InputError text = ExpectInputError([&] { file.ReadDataset<double>("/text", {1}); });
  EXPECT_EQ(text.place(), "/text");

  InputError missing = ExpectInputError([&] { file.ReadDataset<double>("/grp/nothing", {1}); });
  EXPECT_EQ(missing.file(), path);
  EXPECT_EQ(missing.place(), "/grp/nothing");
  EXPECT_CONTAINS(missing.problem(), "missing");

  InputError group = ExpectInputError([&] { file.ReadDataset<double>("/grp", {1}); });
  EXPECT_CONTAINS(group.problem(), "not a dataset");

  InputError not_text = ExpectInputError([&] { file.ReadString("/big"); });
  EXPECT_CONTAINS(not_text.problem(), "one text");
}

// OpenDataset tries H5Dopen2 first and says what is wrong only when it fails:
// the same errors as checking first (a missing link at any depth, a group,
// a dangling soft link), and a dataset opened after a failed open.
TEST(Hdf5File, OpenDatasetNamesWhatIsMissingOrNotADataset) {
  test::TempDir dir;
  const std::string path = dir.File("open.h5");
  {
    File file = File::Create(path);
    file.WriteDataset<float>("/grp/values", std::vector<float>(6, 1.f), {2, 3});
    file.WriteStringAttribute("/grp", "unit", "px");
    ASSERT_GE(H5Lcreate_soft("/grp/gone", file.id(), "/dangling", H5P_DEFAULT, H5P_DEFAULT), 0);
    file.Close();
  }
  const File file = File::Open(path);
  for (const char* missing : {"/nothing", "/nothing/values", "/grp/nothing", "/dangling"}) {
    SCOPED_TRACE(missing);
    const InputError error = ExpectInputError([&] { file.OpenDataset(missing); });
    EXPECT_EQ(error.file(), path);
    EXPECT_EQ(error.place(), missing);
    EXPECT_EQ(error.problem(), "the dataset is missing");
  }
  for (const char* group : {"/", "/grp"}) {
    const InputError error = ExpectInputError([&] { file.OpenDataset(group); });
    EXPECT_EQ(error.place(), group);
    EXPECT_EQ(error.problem(), "is not a dataset");
  }
  // HasAttribute asks H5Aexists_by_name alone: a missing object is "no".
  for (const char* object : {"/nothing", "/nothing/values", "/dangling", "/grp/values"}) {
    EXPECT_FALSE(file.HasAttribute(object, "unit")) << object;
  }
  EXPECT_TRUE(file.HasAttribute("/grp", "unit"));
  // A failed open leaves no HDF5 error behind for the next call.
  EXPECT_EQ(file.OpenDataset("/grp/values").dims(), (Dims{2, 3}));
  EXPECT_EQ(TakeErrorStack(), "");
}

// Attributes are opened before anything asks whether they exist (one walk of
// the object's path, not two); the checks that say what is wrong run only
// when the open fails, with the same errors.
TEST(Hdf5File, ReadAttributeNamesWhatIsMissing) {
  test::TempDir dir;
  const std::string path = dir.File("attributes.h5");
  {
    File file = File::Create(path);
    file.WriteDataset<float>("/grp/values", std::vector<float>(6, 1.f), {2, 3});
    file.WriteNumberAttribute<int32_t>("/grp/values", "bit_depth", 12);
    file.WriteStringAttribute("/grp", "unit", "px");
    file.Close();
  }
  const File file = File::Open(path);
  EXPECT_EQ(file.ReadNumberAttribute<int32_t>("/grp/values", "bit_depth"), 12);
  EXPECT_EQ(file.ReadStringAttribute("/grp", "unit"), "px");
  const std::pair<const char*, const char*> missing[] = {
      {"/grp/values", "unit"}, {"/grp", "bit_depth"}, {"/nothing", "bit_depth"}};
  for (const auto& [object, name] : missing) {
    SCOPED_TRACE(std::string(object) + " " + name);
    const InputError number =
        ExpectInputError([&] { file.ReadNumberAttribute<int32_t>(object, name); });
    EXPECT_EQ(number.file(), path);
    EXPECT_EQ(number.place(), "attribute '" + std::string(name) + "' of " + object);
    EXPECT_EQ(number.problem(), "the attribute is missing");
    const InputError text = ExpectInputError([&] { file.ReadStringAttribute(object, name); });
    EXPECT_EQ(text.problem(), "the attribute is missing");
  }
  // A failed open leaves no HDF5 error behind for the next call.
  EXPECT_EQ(TakeErrorStack(), "");
  EXPECT_EQ(file.ReadNumberAttribute<int32_t>("/grp/values", "bit_depth"), 12);
}

TEST(Hdf5File, StringsAndAttributesRoundTrip) {
  File file = File::CreateInMemory("strings");
  std::string yaml = "format: mc.calibration\ncameras:\n  - id: cam01 # ü\n";
  file.WriteString("/calibration", yaml);
  file.WriteString("/empty", "");
  std::vector<std::string> ids = {"cam01", "cam02", "κάμερα"};
  file.WriteStringList("/camera_ids", ids);
  file.WriteStringList("/none", {});
  file.WriteStringAttribute("/", "format", "mc.centroids");
  file.WriteStringListAttribute("/", "inputs", {"a.h5", "b.yaml"});
  file.WriteStringListAttribute("/", "no_inputs", {});
  file.WriteNumberAttribute<double>("/", "frame_rate_hz", 29.97);
  file.WriteNumberAttribute<int64_t>("/", "count", -5);
  std::vector<uint32_t> array = {1, 2, 3};
  file.WriteNumberArrayAttribute<uint32_t>("/camera_ids", "numbers", array);
  // Replacing an attribute.
  file.WriteNumberAttribute<int64_t>("/", "count", 12);

  File copy = File::OpenFromMemory(file.ToBytes(), "copy.h5");
  EXPECT_EQ(copy.ReadString("/calibration"), yaml);
  EXPECT_EQ(copy.ReadString("/empty"), "");
  EXPECT_EQ(copy.ReadStringList("/camera_ids"), ids);
  EXPECT_TRUE(copy.ReadStringList("/none").empty());
  EXPECT_EQ(copy.ReadStringAttribute("/", "format"), "mc.centroids");
  EXPECT_EQ(copy.ReadStringListAttribute("/", "inputs"),
            (std::vector<std::string>{"a.h5", "b.yaml"}));
  EXPECT_TRUE(copy.ReadStringListAttribute("/", "no_inputs").empty());
  EXPECT_EQ(copy.ReadNumberAttribute<double>("/", "frame_rate_hz"), 29.97);
  EXPECT_EQ(copy.ReadNumberAttribute<int64_t>("/", "count"), 12);
  EXPECT_EQ(copy.ReadNumberArrayAttribute<uint32_t>("/camera_ids", "numbers"), array);
  EXPECT_TRUE(copy.HasAttribute("/", "format"));
  EXPECT_FALSE(copy.HasAttribute("/", "absent"));
  EXPECT_FALSE(copy.HasAttribute("/no_such_object", "format"));

  InputError missing = ExpectInputError([&] { copy.ReadStringAttribute("/", "creator"); });
  EXPECT_EQ(missing.file(), "copy.h5");
  EXPECT_EQ(missing.place(), "root attribute 'creator'");
  InputError wrong = ExpectInputError([&] { copy.ReadStringAttribute("/", "count"); });
  EXPECT_CONTAINS(wrong.problem(), "text is expected");
  InputError list = ExpectInputError([&] { copy.ReadString("/camera_ids"); });
  EXPECT_CONTAINS(list.problem(), "one text");
  InputError number = ExpectInputError([&] { copy.ReadNumberAttribute<double>("/", "format"); });
  EXPECT_EQ(number.place(), "root attribute 'format'");
}

TEST(Hdf5File, ReadsFixedLengthStringsAsOtherWritersStoreThem) {
  File file = File::CreateInMemory();
  // What h5py writes for a numpy array of bytes: fixed length, NUL padded.
  DatatypeHandle type(H5Tcopy(H5T_C_S1));
  H5Tset_size(type.get(), 6);
  H5Tset_strpad(type.get(), H5T_STR_NULLPAD);
  hsize_t count = 2;
  DataspaceHandle space(H5Screate_simple(1, &count, nullptr));
  DatasetHandle dataset(H5Dcreate2(file.id(), "/ids", type.get(), space.get(), H5P_DEFAULT,
                                   H5P_DEFAULT, H5P_DEFAULT));
  const char data[12] = {'c', 'a', 'm', '1', 0, 0, 'c', 'a', 'm', '0', '2', 0};
  ASSERT_GE(H5Dwrite(dataset.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data), 0);
  dataset.Reset();
  EXPECT_EQ(file.ReadStringList("/ids"), (std::vector<std::string>{"cam1", "cam02"}));

  H5Tset_strpad(type.get(), H5T_STR_SPACEPAD);
  DataspaceHandle scalar(H5Screate(H5S_SCALAR));
  DatasetHandle text(H5Dcreate2(file.id(), "/text", type.get(), scalar.get(), H5P_DEFAULT,
                                H5P_DEFAULT, H5P_DEFAULT));
  ASSERT_GE(H5Dwrite(text.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, "ab    "), 0);
  text.Reset();
  EXPECT_EQ(file.ReadString("/text"), "ab");
}

TEST(Hdf5File, ExtendibleDatasetAppendsRows) {
  File file = File::CreateInMemory();
  DatasetOptions options;
  options.extendible = true;
  options.chunk = {4, 3};
  Dataset dataset = file.CreateDataset<double>("/rows", {0, 3}, options);
  std::vector<double> all;
  for (int block = 0; block < 5; ++block) {
    std::vector<double> rows(3 * (block + 1));
    std::iota(rows.begin(), rows.end(), static_cast<double>(all.size()));
    dataset.Append<double>(rows);
    all.insert(all.end(), rows.begin(), rows.end());
  }
  EXPECT_EQ(dataset.dims(), (Dims{15, 3}));
  std::vector<double> middle(6);
  dataset.ReadRows<double>(4, 2, middle.data());
  EXPECT_EQ(middle, std::vector<double>(all.begin() + 12, all.begin() + 18));
  EXPECT_EQ(file.ReadDataset<double>("/rows", {15, 3}), all);

  DatasetOptions extendible;
  extendible.extendible = true;
  Dataset ints = file.CreateDataset<int64_t>("/ints", {0}, extendible);
  std::vector<int64_t> one = {42};
  ints.Append<int64_t>(one);
  ints.Resize(3);  // rows of the fill value
  EXPECT_EQ(file.ReadDataset<int64_t>("/ints", {3}), (std::vector<int64_t>{42, 0, 0}));
}

TEST(Hdf5File, DirectChunkWritesReadBackThroughTheDeflateFilter) {
  test::TempDir dir;
  std::string path = dir.File("images.h5");
  const hsize_t height = 48, width = 64;
  std::mt19937 random(7);
  std::vector<std::vector<uint16_t>> images;
  {
    File file = File::Create(path);
    DatasetOptions options;
    options.extendible = true;
    options.chunk = {1, height, width};
    options.deflate_level = 1;
    options.shuffle = false;  // direct chunks hold plain zlib streams
    Dataset dataset = file.CreateDataset<uint16_t>("/images", {0, height, width}, options);
    std::vector<uint8_t> chunk;
    for (hsize_t frame = 0; frame < 4; ++frame) {
      std::vector<uint16_t> image(height * width, 0);
      if (frame == 2) {
        // Noise does not compress: stored raw with the deflate bit masked.
        for (uint16_t& pixel : image) pixel = static_cast<uint16_t>(random());
      } else {
        for (int blob = 0; blob < 5; ++blob) image[random() % image.size()] = 4000 + blob;
      }
      uint32_t mask = DeflateChunk(image.data(), image.size() * 2, 1, &chunk);
      EXPECT_EQ(mask, frame == 2 ? 1u : 0u);
      dataset.Resize(frame + 1);
      if (frame == 3) continue;  // a frame never written reads as zeros
      dataset.WriteChunk({frame, 0, 0}, chunk.data(), chunk.size(), mask);
      images.push_back(image);
    }
    images.push_back(std::vector<uint16_t>(height * width, 0));
    std::optional<ChunkInfo> info = dataset.ChunkAt({0, 0, 0});
    ASSERT_TRUE(info.has_value());
    EXPECT_LT(info->size, height * width * 2 / 10);
    EXPECT_FALSE(dataset.ChunkAt({3, 0, 0}).has_value());
    file.Close();
  }
  File file = File::Open(path);
  Dataset dataset = file.OpenDataset("/images");
  for (hsize_t frame = 0; frame < 4; ++frame) {
    std::vector<uint16_t> image(height * width);
    dataset.ReadRows<uint16_t>(frame, 1, image.data());
    EXPECT_EQ(image, images[frame]) << "frame " << frame;
  }
}

// FramesReader reads stored chunks with pread outside HDF5: the descriptor
// and ChunkAt's address give exactly the bytes H5Dread_chunk gives.
TEST(Hdf5File, ChunkReadDescriptorReadsTheStoredChunk) {
  test::TempDir dir;
  const std::string path = dir.File("chunks.h5");
  {
    File file = File::Create(path);
    DatasetOptions options;
    options.chunk = {1, 16, 16};
    options.deflate_level = 1;
    options.shuffle = false;
    file.WriteDataset<uint8_t>("/images", Sequence<uint8_t>(3 * 16 * 16, 0.1), {3, 16, 16},
                               options);
    file.Close();
  }
  File file = File::Open(path);
  const int fd = file.ChunkReadDescriptor();
  ASSERT_GE(fd, 0);
  const Dataset images = file.OpenDataset("/images");
  for (hsize_t frame = 0; frame < 3; ++frame) {
    std::vector<uint8_t> through_hdf5;
    uint32_t mask = 0;
    ASSERT_TRUE(images.ReadChunk({frame, 0, 0}, &through_hdf5, &mask));
    const std::optional<ChunkInfo> info = images.ChunkAt({frame, 0, 0});
    ASSERT_TRUE(info.has_value());
    std::vector<uint8_t> direct(info->size);
    ASSERT_EQ(::pread(fd, direct.data(), direct.size(), static_cast<off_t>(info->address)),
              static_cast<ssize_t>(direct.size()));
    EXPECT_EQ(direct, through_hdf5) << "frame " << frame;
    EXPECT_EQ(info->filter_mask, mask);
  }
  const std::vector<uint8_t> bytes = file.ToBytes();
  EXPECT_EQ(File::OpenFromMemory(bytes, "memory").ChunkReadDescriptor(), -1);
}

// This test links the shared libhdf5: plugins stay on (the statically linked
// tools' side is in tests/tools/mc-triangulate/tool_test.cc), and a dataset
// whose filter exists nowhere is an error naming the filter, for whole and
// row reads; the rest of the file still reads.
TEST(Hdf5Plugins, SharedLibraryKeepsPluginsAndNamesAMissingFilter) {
  EXPECT_FALSE(Hdf5LinkedStatically());
  EXPECT_TRUE(PluginLoadingEnabled());
  test::TempDir dir;
  const std::string path = dir.File("filtered.h5");
  {
    File file = File::Create(path);
    file.WriteDataset<double>("/values", Sequence<double>(12, 0.5), {4, 3});
    file.WriteString("/text", "some text");
    file.Close();
  }
  constexpr int kNowhere = 32099;  // no HDF5 filter or plugin has this id
  test::StoreThroughFilter(path, "/values", kNowhere);
  File file = File::Open(path);
  for (int read = 0; read < 2; ++read) {
    const InputError error = ExpectInputError([&] {
      std::vector<double> values(12);
      if (read == 0) {
        values = file.ReadDataset<double>("/values", {4, 3});
      } else {
        file.OpenDataset("/values").ReadRows<double>(1, 2, values.data());
      }
    });
    EXPECT_EQ(error.file(), path);
    EXPECT_EQ(error.place(), "/values");
    EXPECT_CONTAINS(error.problem(), "HDF5 filter 32099");
    EXPECT_CONTAINS(error.problem(), "cannot load here");
    EXPECT_CONTAINS(error.remedy(), "HDF5_PLUGIN_PATH");
  }
  EXPECT_EQ(file.ReadString("/text"), "some text");  // the rest of the file reads
}

TEST(Hdf5File, OpenErrorsNameTheFileAndSayWhatIsWrong) {
  test::TempDir dir;
  InputError missing = ExpectInputError([&] { File::Open(dir.File("absent.h5")); });
  EXPECT_EQ(missing.file(), dir.File("absent.h5"));
  EXPECT_CONTAINS(missing.problem(), "does not exist");

  InputError directory = ExpectInputError([&] { File::Open(dir.path().string()); });
  EXPECT_CONTAINS(directory.problem(), "directory");

  std::string text = dir.File("text.h5");
  test::WriteTextFile(text, "format: mc.model\nthis is YAML, not HDF5\n");
  InputError not_hdf5 = ExpectInputError([&] { File::Open(text); });
  EXPECT_EQ(not_hdf5.file(), text);
  EXPECT_CONTAINS(not_hdf5.problem(), "not an HDF5 file");

  std::string empty = dir.File("empty.h5");
  test::WriteTextFile(empty, "");
  EXPECT_CONTAINS(ExpectInputError([&] { File::Open(empty); }).problem(), "not an HDF5 file");

  // A file cut in half.
  std::string whole = dir.File("whole.h5");
  {
    File file = File::Create(whole);
    file.WriteDataset<double>("/data", std::vector<double>(20000, 1.0), {20000});
    file.Close();
  }
  std::string cut = dir.File("cut.h5");
  std::filesystem::copy_file(whole, cut);
  std::filesystem::resize_file(cut, std::filesystem::file_size(whole) / 2);
  InputError truncated = ExpectInputError([&] { File::Open(cut); });
  EXPECT_EQ(truncated.file(), cut);
  EXPECT_CONTAINS(truncated.problem(), "truncated");

  // Permissions: root reads everything, so as root check them in a child
  // that has become an ordinary user.
  std::filesystem::permissions(whole, std::filesystem::perms::none);
  std::string locked_directory = dir.File("locked");
  std::filesystem::create_directory(locked_directory);
  std::filesystem::permissions(
      locked_directory, std::filesystem::perms::owner_read | std::filesystem::perms::owner_exec);
  auto check_permissions = [&]() -> int {
    try {
      File::Open(whole);
      return 10;
    } catch (const InputError& error) {
      if (error.problem().find("Permission denied") == std::string::npos) return 11;
      if (error.remedy().find("permissions") == std::string::npos) return 12;
    }
    try {
      File::Create(locked_directory + "/new.h5");
      return 13;
    } catch (const InputError& error) {
      if (error.problem().find("permission denied") == std::string::npos) return 14;
    }
    return 0;
  };
  if (::geteuid() != 0) {
    EXPECT_EQ(check_permissions(), 0);
  } else {
    std::filesystem::permissions(dir.path(), std::filesystem::perms::all,
                                 std::filesystem::perm_options::add);
    pid_t child = ::fork();
    if (child == 0) {
      if (::setgid(65534) != 0 || ::setuid(65534) != 0) ::_exit(20);  // nobody
      ::_exit(check_permissions());
    }
    int status = 0;
    ::waitpid(child, &status, 0);
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 0) << "see check_permissions for the code";
  }

  InputError no_directory = ExpectInputError([&] { File::Create(dir.File("no/such/dir.h5")); });
  EXPECT_CONTAINS(no_directory.problem(), "does not exist");
}

TEST(Hdf5File, ErrorsAreNotPrintedByHdf5) {
  test::TempDir dir;
  File file = File::Create(dir.File("quiet.h5"));
  file.WriteDataset<double>("/x", std::vector<double>(2, 0.0), {2});
  testing::internal::CaptureStderr();
  // HDF5 itself fails here (the dataset exists): its stack goes into the message.
  InputError twice =
      ExpectInputError([&] { file.WriteDataset<double>("/x", std::vector<double>(2, 0.0), {2}); });
  std::string printed = testing::internal::GetCapturedStderr();
  EXPECT_EQ(printed, "");
  EXPECT_EQ(twice.place(), "/x");
  EXPECT_CONTAINS(twice.problem(), "cannot create the dataset (HDF5: ");
  EXPECT_CONTAINS(twice.problem(), "already exists");
  EXPECT_EQ(TakeErrorStack(), "");
}

TEST(Hdf5File, ErrorsOnAnotherThreadAreNotPrintedEither) {
  File file = File::CreateInMemory("threads");
  file.WriteDataset<double>("/x", std::vector<double>(2, 0.0), {2});
  Dataset dataset = file.OpenDataset("/x");
  testing::internal::CaptureStderr();
  std::string problem;
  std::thread thread([&] {
    try {
      dataset.ChunkAt({5});  // HDF5 fails inside: the dataset is not chunked
    } catch (const InputError& error) {
      problem = error.problem();
    }
  });
  thread.join();
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
  EXPECT_CONTAINS(problem, "cannot locate the chunk at [5]");
}

TEST(Hdf5File, MemoryFilesAreIndependentAndRoundTripThroughBytes) {
  File first = File::CreateInMemory("same-name");
  File second = File::CreateInMemory("same-name");
  first.WriteDataset<int32_t>("/v", std::vector<int32_t>{1, 2}, {2});
  second.WriteDataset<int32_t>("/v", std::vector<int32_t>{3, 4, 5}, {3});
  std::vector<uint8_t> first_bytes = first.ToBytes();
  std::vector<uint8_t> second_bytes = second.ToBytes();
  File a = File::OpenFromMemory(first_bytes, "a");
  File b = File::OpenFromMemory(second_bytes, "b");
  EXPECT_EQ(a.ReadDataset<int32_t>("/v", {2}), (std::vector<int32_t>{1, 2}));
  EXPECT_EQ(b.ReadDataset<int32_t>("/v", {3}), (std::vector<int32_t>{3, 4, 5}));

  // A disk file's bytes open from memory too.
  test::TempDir dir;
  {
    File disk = File::Create(dir.File("disk.h5"));
    disk.WriteString("/text", "on disk");
    disk.Close();
  }
  std::ifstream in(dir.File("disk.h5"), std::ios::binary);
  std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                             std::istreambuf_iterator<char>());
  EXPECT_EQ(File::OpenFromMemory(bytes, "-").ReadString("/text"), "on disk");

  std::vector<uint8_t> garbage(4096, 0x42);
  InputError error = ExpectInputError([&] { File::OpenFromMemory(garbage, "-"); });
  EXPECT_EQ(error.file(), "-");
  EXPECT_CONTAINS(error.problem(), "not an HDF5 file");

  std::vector<uint8_t> cut(first_bytes.begin(), first_bytes.begin() + first_bytes.size() / 2);
  EXPECT_THROW(File::OpenFromMemory(cut, "-"), InputError);
}

TEST(Hdf5File, CopiesObjectsAndAttributes) {
  File source = File::CreateInMemory("source");
  source.WriteStringAttribute("/", "format", "mc.points");
  source.WriteStringListAttribute("/", "inputs", {"x", "y"});
  source.WriteNumberAttribute<double>("/", "frame_rate_hz", 100.0);
  DatasetOptions deflated;
  deflated.deflate_level = 1;
  source.WriteDataset<float>("/points/x", std::vector<float>{1.5f, 2.5f}, {2}, deflated);
  source.WriteStringAttribute("/points/x", "unit", "m");
  source.WriteString("/model", "links: []");

  File target = File::CreateInMemory("target");
  source.CopyAttributes("/", target, "/");
  source.CopyObject("/points", target, "/points");
  EXPECT_EQ(target.ReadStringAttribute("/", "format"), "mc.points");
  EXPECT_EQ(target.ReadStringListAttribute("/", "inputs"), (std::vector<std::string>{"x", "y"}));
  EXPECT_EQ(target.ReadNumberAttribute<double>("/", "frame_rate_hz"), 100.0);
  EXPECT_EQ(target.ReadDataset<float>("/points/x", {2}), (std::vector<float>{1.5f, 2.5f}));
  EXPECT_EQ(target.ReadStringAttribute("/points/x", "unit"), "m");
  EXPECT_FALSE(target.Exists("/model"));
}

}  // namespace
}  // namespace mc::h5

namespace mc {
namespace {

// Found by fuzzing (fuzz/regressions/stage_hdf5): a global heap collection
// whose free-space record has size 0 makes HDF5 1.10.8 loop forever on the
// first string read; the image check refuses it first, naming the byte.
TEST(Hdf5File, DamagedGlobalHeapIsRefusedNotHung) {
  h5::File file = h5::File::CreateInMemory("strings");
  file.WriteStringAttribute("/", "format", "mc.pose");
  file.WriteStringAttribute("/", "creator", "test");
  std::vector<uint8_t> image = file.ToBytes();
  file.Close();
  EXPECT_FALSE(h5::FindDamagedGlobalHeap(image).has_value());
  EXPECT_EQ(h5::File::OpenFromMemory(image, "ok.h5").ReadStringAttribute("/", "format"), "mc.pose");
  // The collection's last record is its free space: give it size 0.
  const std::string signature = "GCOL\x01";
  const auto gcol = std::search(image.begin(), image.end(), signature.begin(), signature.end());
  ASSERT_NE(gcol, image.end());
  size_t object = (gcol - image.begin()) + 16;
  while (image[object] != 0 || image[object + 1] != 0) {
    uint64_t size = 0;
    for (int i = 7; i >= 0; --i) size = (size << 8) | image[object + 8 + i];
    object += 16 + (size + 7) / 8 * 8;
  }
  for (int i = 0; i < 8; ++i) image[object + 8 + i] = 0;
  const std::optional<h5::DamagedPlace> damaged = h5::FindDamagedGlobalHeap(image);
  ASSERT_TRUE(damaged.has_value());
  EXPECT_EQ(damaged->byte, static_cast<int64_t>(object));
  const InputError e = test::ExpectInputError([&] { h5::File::OpenFromMemory(image, "bad.h5"); });
  EXPECT_EQ(e.file(), "bad.h5");
  EXPECT_EQ(e.place(), "byte " + std::to_string(object));
  EXPECT_CONTAINS(e.what(), "free-space record of 0 bytes");
}

}  // namespace
}  // namespace mc
