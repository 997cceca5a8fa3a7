#pragma once
/// @file
/// CRC-32 as MCAP uses it (the zlib/PNG CRC: reflected polynomial 0xEDB88320, initial value
/// and final XOR 0xFFFFFFFF), computed incrementally over pieces of a byte stream.

#include <cstddef>
#include <cstdint>

namespace derivlab::mcap {

/// A running CRC-32: Update() with each piece, Value() for the CRC of all pieces so far.
class Crc32 {
 public:
  /// Adds `size` bytes at `data`.
  void Update(const void* data, std::size_t size) noexcept;
  /// The CRC-32 of every byte added since construction (or Reset()).
  std::uint32_t Value() const noexcept { return state_ ^ 0xFFFFFFFFu; }
  void Reset() noexcept { state_ = 0xFFFFFFFFu; }

 private:
  std::uint32_t state_ = 0xFFFFFFFFu;
};

/// The CRC-32 of one buffer.
std::uint32_t ComputeCrc32(const void* data, std::size_t size) noexcept;

}  // namespace derivlab::mcap
