// MCAP field types (String, Bytes, Map, Array) written and read little-endian, bounds-checked.
#include "bytes.h"

namespace derivlab::mcap::detail {

void ByteWriter::Str(std::string_view s) {
  U32(static_cast<std::uint32_t>(s.size()));
  Raw(s.data(), s.size());
}

void ByteWriter::Bytes32(const Bytes& b) {
  U32(static_cast<std::uint32_t>(b.size()));
  Raw(b.data(), b.size());
}

void ByteWriter::StrMap(const KeyValues& m) {
  const std::size_t at = out_.size();
  U32(0);  // byte length, filled in below
  for (const auto& [k, v] : m) {
    Str(k);
    Str(v);
  }
  const auto n = static_cast<std::uint32_t>(out_.size() - at - 4);
  for (int i = 0; i < 4; ++i) out_[at + i] = static_cast<std::uint8_t>(n >> (8 * i));
}

void ByteWriter::U16U64Map(const std::map<std::uint16_t, std::uint64_t>& m) {
  U32(static_cast<std::uint32_t>(m.size() * 10));
  for (const auto& [k, v] : m) {
    U16(k);
    U64(v);
  }
}

std::size_t ByteWriter::BeginRecord(Opcode op) {
  U8(static_cast<std::uint8_t>(op));
  const std::size_t at = out_.size();
  U64(0);
  return at;
}

void ByteWriter::EndRecord(std::size_t at) {
  const std::uint64_t n = out_.size() - at - 8;
  for (int i = 0; i < 8; ++i) out_[at + i] = static_cast<std::uint8_t>(n >> (8 * i));
}

void ByteReader::Need(std::uint64_t n, const char* field) const {
  if (n > size_ - pos_) {
    throw FieldError(FileOffset(), std::string(field) + " needs " + std::to_string(n) +
                                       " bytes, the record has " + std::to_string(size_ - pos_) +
                                       " left");
  }
}

std::uint64_t ByteReader::Le(int n, const char* field) {
  Need(static_cast<std::uint64_t>(n), field);
  std::uint64_t v = 0;
  for (int i = 0; i < n; ++i) v |= static_cast<std::uint64_t>(data_[pos_ + i]) << (8 * i);
  pos_ += static_cast<std::size_t>(n);
  return v;
}

const std::uint8_t* ByteReader::Take(std::uint64_t n, const char* field) {
  Need(n, field);
  const std::uint8_t* p = data_ + pos_;
  pos_ += static_cast<std::size_t>(n);
  return p;
}

std::string ByteReader::Str(const char* field) {
  const std::uint32_t n = U32(field);
  const std::uint8_t* p = Take(n, field);
  return std::string(reinterpret_cast<const char*>(p), n);
}

Bytes ByteReader::Bytes32(const char* field) {
  const std::uint32_t n = U32(field);
  const std::uint8_t* p = Take(n, field);
  return Bytes(p, p + n);
}

KeyValues ByteReader::StrMap(const char* field) {
  const std::uint32_t n = U32(field);
  const std::uint64_t start = FileOffset();
  ByteReader entries(Take(n, field), n, start);
  KeyValues m;
  while (entries.Remaining() > 0) {
    std::string k = entries.Str(field);
    m[std::move(k)] = entries.Str(field);
  }
  return m;
}

std::map<std::uint16_t, std::uint64_t> ByteReader::U16U64Map(const char* field) {
  const std::uint32_t n = U32(field);
  const std::uint64_t start = FileOffset();
  ByteReader entries(Take(n, field), n, start);
  std::map<std::uint16_t, std::uint64_t> m;
  while (entries.Remaining() > 0) {
    const std::uint16_t k = entries.U16(field);
    m[k] = entries.U64(field);
  }
  return m;
}

}  // namespace derivlab::mcap::detail
