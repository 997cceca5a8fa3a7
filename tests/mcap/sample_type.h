#pragma once
// The IDL struct the MCAP tests record, its schema text and its CDR encoding, shared by the
// gtest suite and the program that writes the file the reference TypeScript reader checks.

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "derivlab/mcap/cdr.h"

namespace derivlab::mcap::testing {

/// The OMG IDL of Reading: one self-contained schema, as the recorder writes them.
inline const char* kReadingIdl = R"(module derivlab {
  module test {
    struct Reading {
      uint32 seq;
      int64 stamp_ns;
      double value;
      float gain;
      boolean valid;
      string label;
      sequence<double> window;
      int16 code;
      octet flags;
    };
  };
};
)";
inline const char* kReadingName = "derivlab::test::Reading";

struct Reading {
  std::uint32_t seq = 0;
  std::int64_t stamp_ns = 0;
  double value = 0.0;
  float gain = 0.0f;
  bool valid = false;
  std::string label;
  std::vector<double> window;
  std::int16_t code = 0;
  std::uint8_t flags = 0;
};

/// Sample `i` of channel `channel`: every member depends on both (so a swapped or shifted
/// message shows), the label and the window vary in length (so alignment is exercised).
inline Reading MakeReading(int channel, std::uint32_t i) {
  Reading r;
  r.seq = i;
  r.stamp_ns = 1'700'000'000'000'000'000LL + static_cast<std::int64_t>(i) * 1'000'000 + channel;
  r.value = std::sin(0.01 * i + channel) * 1e3;
  r.gain = static_cast<float>(channel) + 0.25f * static_cast<float>(i % 7);
  r.valid = (i + channel) % 3 != 0;
  r.label = "ch" + std::to_string(channel) + "-" + std::string(i % 5, 'x');
  for (std::uint32_t k = 0; k < (i + channel) % 4; ++k) r.window.push_back(0.5 * k - i);
  r.code = static_cast<std::int16_t>(-static_cast<int>(i % 300) + channel);
  r.flags = static_cast<std::uint8_t>((i * 37u + channel) & 0xFFu);
  return r;
}

inline std::vector<std::uint8_t> EncodeReading(const Reading& r) {
  cdr::Writer w;
  w.Write(r.seq);
  w.Write(r.stamp_ns);
  w.Write(r.value);
  w.Write(r.gain);
  w.Write(r.valid);
  w.WriteString(r.label);
  w.WriteSequence(r.window);
  w.Write(r.code);
  w.Write(r.flags);
  return w.bytes();
}

inline Reading DecodeReading(const std::vector<std::uint8_t>& bytes) {
  cdr::Reader c(bytes.data(), bytes.size());
  Reading r;
  r.seq = c.Read<std::uint32_t>();
  r.stamp_ns = c.Read<std::int64_t>();
  r.value = c.Read<double>();
  r.gain = c.Read<float>();
  r.valid = c.Read<bool>();
  r.label = c.ReadString();
  r.window = c.ReadSequence<double>();
  r.code = c.Read<std::int16_t>();
  r.flags = c.Read<std::uint8_t>();
  return r;
}

}  // namespace derivlab::mcap::testing
