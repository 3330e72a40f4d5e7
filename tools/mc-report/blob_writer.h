#pragma once

// The page's binary data: typed arrays packed into one buffer (each at a
// 4-byte aligned offset, so the page views them without copying), deflated
// (zlib stream: the browser's DecompressionStream("deflate") reads it) and
// base64-encoded into a <script> element.

#include <cstdint>
#include <span>
#include <string>
#include <string_view>

namespace mc {

class BlobWriter {
 public:
  // Appends the values; returns their JSON descriptor {"o":byte offset,
  // "n":count,"t":type} (type: "u8", "u16", "i16", "i32", "f32").
  std::string Add(std::span<const uint8_t> values);
  std::string Add(std::span<const uint16_t> values);
  std::string Add(std::span<const int16_t> values);
  std::string Add(std::span<const int32_t> values);
  std::string Add(std::span<const float> values);

  const std::string& bytes() const { return bytes_; }

 private:
  std::string Append(const void* data, size_t count, size_t item_size, const char* type);
  std::string bytes_;
};

// `bytes` as one zlib stream (RFC 1950). Throws std::runtime_error when zlib
// fails (out of memory).
std::string ZlibCompress(std::string_view bytes);
// Standard base64 (RFC 4648, with padding).
std::string Base64Encode(std::string_view bytes);

}  // namespace mc
