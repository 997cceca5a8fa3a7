#pragma once
/// @file
/// A small little-endian XCDR1 (plain CDR) encoder and decoder for final structs of primitive
/// members, strings and sequences: what a DDS writer puts on the wire for such a type, after
/// the 4-byte encapsulation header 00 01 00 00 (CDR_LE). Each primitive is aligned to its own
/// size (8-byte values to 8: XCDR1), counted from the first byte after the header. A string
/// is a uint32 length that counts the terminating NUL, the bytes and the NUL; a sequence is a
/// uint32 element count and the elements.

#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace derivlab::mcap::cdr {

/// The encapsulation header of little-endian plain CDR.
inline constexpr std::uint8_t kEncapsulationLe[4] = {0x00, 0x01, 0x00, 0x00};

/// Builds one serialized sample. Call the Write functions in the order of the IDL members.
class Writer {
 public:
  Writer() { out_.assign(kEncapsulationLe, kEncapsulationLe + 4); }

  /// A primitive member (bool, integers, float, double).
  template <typename T>
  void Write(T v) {
    static_assert(std::is_arithmetic_v<T>, "CDR primitives only");
    if constexpr (std::is_same_v<T, bool>) {
      out_.push_back(v ? 1 : 0);
    } else {
      Align(sizeof(T));
      const auto at = out_.size();
      out_.resize(at + sizeof(T));
      std::memcpy(out_.data() + at, &v, sizeof(T));  // little-endian host
    }
  }
  /// A string member.
  void WriteString(const std::string& s) {
    Write(static_cast<std::uint32_t>(s.size() + 1));
    out_.insert(out_.end(), s.begin(), s.end());
    out_.push_back(0);
  }
  /// A sequence<T> of primitives.
  template <typename T>
  void WriteSequence(const std::vector<T>& v) {
    Write(static_cast<std::uint32_t>(v.size()));
    for (const T& x : v) Write(x);
  }
  /// The sample: header and members.
  const std::vector<std::uint8_t>& bytes() const { return out_; }

 private:
  void Align(std::size_t n) {
    const std::size_t body = out_.size() - 4;
    out_.resize(out_.size() + (n - body % n) % n, 0);
  }
  std::vector<std::uint8_t> out_;
};

/// Reads one serialized sample in the order of the IDL members. Throws std::runtime_error
/// naming the byte offset when a member runs past the end or the header is not CDR_LE.
class Reader {
 public:
  Reader(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {
    if (size < 4 || data[0] != 0x00 || data[1] != 0x01) {
      throw std::runtime_error("CDR: encapsulation header 00 01 (CDR_LE) expected at offset 0");
    }
    pos_ = 4;
  }

  template <typename T>
  T Read() {
    static_assert(std::is_arithmetic_v<T>, "CDR primitives only");
    if constexpr (std::is_same_v<T, bool>) {
      Need(1);
      return data_[pos_++] != 0;
    } else {
      pos_ += (sizeof(T) - (pos_ - 4) % sizeof(T)) % sizeof(T);
      Need(sizeof(T));
      T v;
      std::memcpy(&v, data_ + pos_, sizeof(T));
      pos_ += sizeof(T);
      return v;
    }
  }
  std::string ReadString() {
    const auto n = Read<std::uint32_t>();
    if (n == 0) throw std::runtime_error("CDR: string length 0 at offset " + std::to_string(pos_));
    Need(n);
    std::string s(reinterpret_cast<const char*>(data_ + pos_), n - 1);
    pos_ += n;
    return s;
  }
  template <typename T>
  std::vector<T> ReadSequence() {
    const auto n = Read<std::uint32_t>();
    if (n > size_) {
      throw std::runtime_error("CDR: sequence of " + std::to_string(n) + " elements at offset " +
                               std::to_string(pos_) + " is longer than the sample");
    }
    std::vector<T> v;
    v.reserve(n);
    for (std::uint32_t i = 0; i < n; ++i) v.push_back(Read<T>());
    return v;
  }
  std::size_t offset() const { return pos_; }

 private:
  void Need(std::size_t n) const {
    if (pos_ > size_ || n > size_ - pos_) {
      throw std::runtime_error("CDR: member at offset " + std::to_string(pos_) + " needs " +
                               std::to_string(n) + " bytes, the sample has " +
                               std::to_string(size_ > pos_ ? size_ - pos_ : 0) + " left");
    }
  }
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
};

}  // namespace derivlab::mcap::cdr
