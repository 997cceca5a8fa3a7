// derivlab/mcap/crc32.h: the zlib CRC-32, whole or in pieces.
#include "derivlab/mcap/crc32.h"

#include <gtest/gtest.h>

#include <string>

namespace derivlab::mcap {
namespace {

TEST(Crc32, MatchesTheStandardCheckValue) {
  const std::string check = "123456789";  // the CRC-32 catalogue's check input
  EXPECT_EQ(ComputeCrc32(check.data(), check.size()), 0xCBF43926u);
  EXPECT_EQ(ComputeCrc32(nullptr, 0), 0u);
}

TEST(Crc32, PiecesOfAnyLengthGiveTheCrcOfTheWhole) {
  std::string text;
  for (int i = 0; i < 1000; ++i) text += static_cast<char>(i * 7 + 3);
  const std::uint32_t whole = ComputeCrc32(text.data(), text.size());
  for (std::size_t cut : {0u, 1u, 7u, 8u, 9u, 500u, 999u}) {
    Crc32 crc;
    crc.Update(text.data(), cut);
    crc.Update(text.data() + cut, text.size() - cut);
    EXPECT_EQ(crc.Value(), whole) << "cut at " << cut;
  }
}

}  // namespace
}  // namespace derivlab::mcap
