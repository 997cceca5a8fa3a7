// derivlab/mcap/cdr.h: little-endian XCDR1 with its alignment rules.
#include "derivlab/mcap/cdr.h"

#include <gtest/gtest.h>

#include "sample_type.h"

namespace derivlab::mcap::cdr {
namespace {

TEST(Cdr, PrimitivesAreAlignedToTheirSizeAfterTheEncapsulationHeader) {
  Writer w;
  w.Write<std::uint8_t>(0xAB);
  w.Write<double>(1.0);  // aligned to 8 (XCDR1), counted after the 4-byte header
  w.Write<std::int16_t>(-2);
  w.Write<std::uint32_t>(0x01020304);
  w.WriteString("ab");
  const std::vector<std::uint8_t> expected = {
      0x00, 0x01, 0x00, 0x00,                          // CDR_LE
      0xAB, 0,    0,    0,    0,    0,    0,    0,     // octet, 7 bytes of padding
      0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xF0, 0x3F,  // 1.0
      0xFE, 0xFF, 0,    0,                             // -2, 2 bytes of padding
      0x04, 0x03, 0x02, 0x01,                          // uint32
      0x03, 0x00, 0x00, 0x00, 'a',  'b',  0x00};       // string: length with NUL
  EXPECT_EQ(w.bytes(), expected);

  Reader r(w.bytes().data(), w.bytes().size());
  EXPECT_EQ(r.Read<std::uint8_t>(), 0xAB);
  EXPECT_EQ(r.Read<double>(), 1.0);
  EXPECT_EQ(r.Read<std::int16_t>(), -2);
  EXPECT_EQ(r.Read<std::uint32_t>(), 0x01020304u);
  EXPECT_EQ(r.ReadString(), "ab");
  EXPECT_EQ(r.offset(), expected.size());
}

TEST(Cdr, AStructRoundTrips) {
  for (std::uint32_t i = 0; i < 20; ++i) {
    const auto in = testing::MakeReading(2, i);
    const auto out = testing::DecodeReading(testing::EncodeReading(in));
    EXPECT_EQ(out.seq, in.seq);
    EXPECT_EQ(out.stamp_ns, in.stamp_ns);
    EXPECT_EQ(out.value, in.value);
    EXPECT_EQ(out.gain, in.gain);
    EXPECT_EQ(out.valid, in.valid);
    EXPECT_EQ(out.label, in.label);
    EXPECT_EQ(out.window, in.window);
    EXPECT_EQ(out.code, in.code);
    EXPECT_EQ(out.flags, in.flags);
  }
}

TEST(Cdr, ATruncatedSampleThrowsNamingTheOffset) {
  auto bytes = testing::EncodeReading(testing::MakeReading(1, 3));
  bytes.resize(10);
  try {
    testing::DecodeReading(bytes);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("offset 12"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace derivlab::mcap::cdr
