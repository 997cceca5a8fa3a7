#pragma once
// Little-endian serialization of MCAP's field types (uint8..uint64, String, Bytes, Map,
// Array) into a growing buffer, and a bounds-checked cursor that reads them back and names the
// file offset of whatever does not fit.

#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <string_view>

#include "derivlab/mcap/records.h"

namespace derivlab::mcap::detail {

/// Appends fields to `out` in MCAP's layout.
class ByteWriter {
 public:
  explicit ByteWriter(Bytes& out) : out_(out) {}
  void U8(std::uint8_t v) { out_.push_back(v); }
  void U16(std::uint16_t v) { Le(v, 2); }
  void U32(std::uint32_t v) { Le(v, 4); }
  void U64(std::uint64_t v) { Le(v, 8); }
  void Raw(const void* data, std::size_t size) {
    const auto* p = static_cast<const std::uint8_t*>(data);
    out_.insert(out_.end(), p, p + size);
  }
  /// String: uint32 byte length, then the bytes.
  void Str(std::string_view s);
  /// uint32 length-prefixed Bytes (Schema data).
  void Bytes32(const Bytes& b);
  /// Map<string, string>: uint32 byte length of the entries, then key, value, key, value...
  void StrMap(const KeyValues& m);
  /// Map<uint16, uint64>: uint32 byte length, then (uint16, uint64) pairs.
  void U16U64Map(const std::map<std::uint16_t, std::uint64_t>& m);
  /// Reserves a record's opcode and uint64 length; EndRecord(at) fills in the length.
  std::size_t BeginRecord(Opcode op);
  void EndRecord(std::size_t at);
  std::size_t Size() const { return out_.size(); }

 private:
  void Le(std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) out_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  Bytes& out_;
};

/// A field that does not fit in its record; `offset` is the file offset where it starts.
class FieldError : public std::runtime_error {
 public:
  FieldError(std::uint64_t offset, const std::string& what)
      : std::runtime_error(what), offset_(offset) {}
  std::uint64_t offset() const noexcept { return offset_; }

 private:
  std::uint64_t offset_;
};

/// Reads fields from [data, data + size); `base` is the file offset of `data` (for errors).
/// Every read checks the bounds and throws FieldError naming the offset and the field.
class ByteReader {
 public:
  ByteReader(const std::uint8_t* data, std::size_t size, std::uint64_t base)
      : data_(data), size_(size), base_(base) {}
  std::uint8_t U8(const char* field) { return static_cast<std::uint8_t>(Le(1, field)); }
  std::uint16_t U16(const char* field) { return static_cast<std::uint16_t>(Le(2, field)); }
  std::uint32_t U32(const char* field) { return static_cast<std::uint32_t>(Le(4, field)); }
  std::uint64_t U64(const char* field) { return Le(8, field); }
  std::string Str(const char* field);
  Bytes Bytes32(const char* field);
  /// `n` raw bytes (a uint64 length read by the caller); returns a pointer into the buffer.
  const std::uint8_t* Take(std::uint64_t n, const char* field);
  KeyValues StrMap(const char* field);
  std::map<std::uint16_t, std::uint64_t> U16U64Map(const char* field);
  std::size_t Remaining() const { return size_ - pos_; }
  std::uint64_t FileOffset() const { return base_ + pos_; }

 private:
  std::uint64_t Le(int n, const char* field);
  void Need(std::uint64_t n, const char* field) const;
  const std::uint8_t* data_;
  std::size_t size_;
  std::uint64_t base_;
  std::size_t pos_ = 0;
};

}  // namespace derivlab::mcap::detail
