#include "tools/mc-report/blob_writer.h"

#include <zlib.h>

#include <stdexcept>

namespace mc {

std::string BlobWriter::Append(const void* data, size_t count, size_t item_size, const char* type) {
  bytes_.resize((bytes_.size() + 3) / 4 * 4, '\0');
  const size_t offset = bytes_.size();
  bytes_.append(static_cast<const char*>(data), count * item_size);
  return "{\"o\":" + std::to_string(offset) + ",\"n\":" + std::to_string(count) + ",\"t\":\"" +
         type + "\"}";
}

std::string BlobWriter::Add(std::span<const uint8_t> values) {
  return Append(values.data(), values.size(), 1, "u8");
}
std::string BlobWriter::Add(std::span<const uint16_t> values) {
  return Append(values.data(), values.size(), 2, "u16");
}
std::string BlobWriter::Add(std::span<const int16_t> values) {
  return Append(values.data(), values.size(), 2, "i16");
}
std::string BlobWriter::Add(std::span<const int32_t> values) {
  return Append(values.data(), values.size(), 4, "i32");
}
std::string BlobWriter::Add(std::span<const float> values) {
  return Append(values.data(), values.size(), 4, "f32");
}

std::string ZlibCompress(std::string_view bytes) {
  uLongf size = compressBound(bytes.size());
  std::string out(size, '\0');
  const int status = compress2(reinterpret_cast<Bytef*>(out.data()), &size,
                               reinterpret_cast<const Bytef*>(bytes.data()), bytes.size(), 6);
  if (status != Z_OK)
    throw std::runtime_error("zlib compress2 failed: status " + std::to_string(status));
  out.resize(size);
  return out;
}

std::string Base64Encode(std::string_view bytes) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const uint32_t v = (static_cast<uint8_t>(bytes[i]) << 16) |
                       (static_cast<uint8_t>(bytes[i + 1]) << 8) |
                       static_cast<uint8_t>(bytes[i + 2]);
    out += kAlphabet[v >> 18];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += kAlphabet[v & 63];
  }
  if (i < bytes.size()) {
    uint32_t v = static_cast<uint8_t>(bytes[i]) << 16;
    if (i + 1 < bytes.size()) v |= static_cast<uint8_t>(bytes[i + 1]) << 8;
    out += kAlphabet[v >> 18];
    out += kAlphabet[(v >> 12) & 63];
    out += i + 1 < bytes.size() ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

}  // namespace mc
