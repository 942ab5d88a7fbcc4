// api/gzip: round trips through zlib at every level, the cap on the inflated size (a "gzip
// bomb" stops at the cap), and damaged input.
#include "api/gzip.hpp"

#include <gtest/gtest.h>

#include <random>
#include <string>

namespace chaindyn::api {
namespace {

std::string RandomText(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> digit('0', '9');
  std::string s(n, ' ');
  for (char& c : s) c = static_cast<char>(digit(rng));
  return s;
}

TEST(Gzip, RoundTripsAtEveryLevel) {
  for (const std::size_t n : {std::size_t{0}, std::size_t{1}, std::size_t{70000}, std::size_t{3} << 20}) {
    const std::string text = RandomText(n, static_cast<unsigned>(n));
    for (int level : {1, 6, 9}) {
      const std::string gz = Gzip(text, level);
      ASSERT_GE(gz.size(), 18u);  // 10-byte header + 8-byte trailer (RFC 1952)
      EXPECT_EQ(static_cast<unsigned char>(gz[0]), 0x1f);
      EXPECT_EQ(static_cast<unsigned char>(gz[1]), 0x8b);
      EXPECT_EQ(Gunzip(gz, n), text) << n << " bytes, level " << level;
    }
  }
}

TEST(Gzip, TheInflatedSizeIsCapped) {
  const std::string zeros(20u << 20, '\0');
  const std::string bomb = Gzip(zeros, 9);
  ASSERT_LT(bomb.size(), 64u << 10);  // ~1000:1
  try {
    Gunzip(bomb, 1u << 20);
    FAIL() << "inflated past the cap";
  } catch (const GzipError& e) {
    EXPECT_TRUE(e.too_large());
    EXPECT_NE(std::string(e.what()).find("more than 1048576 bytes"), std::string::npos);
  }
  // Exactly at the cap is fine; one byte below is not.
  EXPECT_EQ(Gunzip(bomb, zeros.size()).size(), zeros.size());
  EXPECT_THROW(Gunzip(bomb, zeros.size() - 1), GzipError);
}

TEST(Gzip, DamagedInputIsAnErrorNotACrash) {
  const std::string text = RandomText(100000, 7);
  const std::string gz = Gzip(text);
  auto error_of = [](const std::string& in) {
    try {
      Gunzip(in, 1u << 20);
    } catch (const GzipError& e) {
      EXPECT_FALSE(e.too_large());
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(error_of(gz.substr(0, gz.size() / 2)).find("truncated"), std::string::npos);
  EXPECT_NE(error_of(gz + "xyz").find("3 bytes follow the gzip data"), std::string::npos);
  EXPECT_NE(error_of(text).find("malformed"), std::string::npos);  // not gzip at all
  std::string flipped = gz;
  flipped[gz.size() - 6] = static_cast<char>(flipped[gz.size() - 6] ^ 0x40);  // the CRC-32 trailer
  EXPECT_NE(error_of(flipped).find("malformed"), std::string::npos);
  EXPECT_NE(error_of("").find("truncated"), std::string::npos);
}

}  // namespace
}  // namespace chaindyn::api
