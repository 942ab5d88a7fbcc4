// api/wire/gzip: round trips through zlib at every level, the cap on the inflated size (a "gzip
// bomb" stops at the cap), and damaged input.
#include "api/wire/gzip.hpp"

#include <gtest/gtest.h>

#include <random>
#include <string>
#include <vector>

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

// The streaming inflater gives the same bytes as the whole-buffer one, whatever the pieces
// its input and output come in (1 byte, 7 bytes, 64 KB).
TEST(Gzip, StreamingInflateEqualsTheWholeInflate) {
  const std::string text = RandomText(300000, 11) + std::string(200000, 'x');
  const std::string gz = Gzip(text, 1);
  for (std::size_t in_piece : {std::size_t{1}, std::size_t{7}, std::size_t{65536}})
    for (std::size_t out_piece : {std::size_t{1}, std::size_t{4093}, std::size_t{65536}}) {
      if (in_piece == 1 && out_piece == 1) continue;  // slow, and covered by the others
      GunzipStream g;
      std::string out;
      std::vector<char> buf(out_piece);
      std::size_t fed = 0;
      std::string_view pending;
      while (!g.done()) {
        if (pending.empty()) {
          ASSERT_LT(fed, gz.size()) << "the member did not end";
          const std::size_t n = std::min(in_piece, gz.size() - fed);
          pending = std::string_view(gz).substr(fed, n);
          fed += n;
        }
        const std::size_t produced = g.Inflate(pending, buf.data(), buf.size());
        out.append(buf.data(), produced);
      }
      EXPECT_EQ(out, text) << in_piece << " / " << out_piece;
      EXPECT_EQ(fed, gz.size());
    }
  GunzipStream bad;
  std::string_view junk = "not gzip at all";
  char buf[64];
  EXPECT_THROW(bad.Inflate(junk, buf, sizeof buf), GzipError);
}

}  // namespace
}  // namespace chaindyn::api
