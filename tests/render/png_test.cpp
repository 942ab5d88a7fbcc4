#include "render/png.hpp"

#include <gtest/gtest.h>

#include <random>

#include "core/types.hpp"

namespace chaindyn::render {
namespace {

std::vector<std::uint8_t> Noise(int w, int h, unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<std::uint8_t> px(4 * static_cast<size_t>(w) * h);
  for (size_t i = 0; i < px.size(); ++i) px[i] = (i % 4 == 3) ? 255 : static_cast<std::uint8_t>(rng());
  return px;
}

TEST(Png, RoundTripIsLosslessAtEveryLevelAndFilter) {
  const int w = 37, h = 23;  // odd sizes: no row-padding assumptions
  const auto px = Noise(w, h, 1);
  for (PngFilter filter : {PngFilter::kNone, PngFilter::kSub, PngFilter::kAdaptive})
    for (int level : {0, 1, 6, 9}) {
      PngOptions o;
      o.level = level;
      o.filter = filter;
      int W = 0, H = 0;
      EXPECT_EQ(DecodePng(EncodePng(px.data(), w, h, false, o), W, H), px)
          << "level " << level << ", filter " << static_cast<int>(filter);
      EXPECT_EQ(W, w);
      EXPECT_EQ(H, h);
    }
}

// The filter is what the option says: PNG stores each row's filter type as the first byte of
// the row in the inflated image data; with level 0 (stored blocks) those bytes can be read in
// the IDAT payload directly. A 1-row image: IDAT = zlib header (2) + stored block header (5) +
// filter byte + pixels.
TEST(Png, RowFilterByteIsTheChosenOne) {
  std::vector<std::uint8_t> px = {10, 20, 30, 255, 11, 21, 31, 255};
  for (auto [filter, byte] : {std::pair{PngFilter::kNone, 0}, std::pair{PngFilter::kSub, 1}}) {
    PngOptions o;
    o.level = 0;
    o.filter = filter;
    const std::string png = EncodePng(px.data(), 2, 1, false, o);
    const std::size_t idat = png.find("IDAT");
    ASSERT_NE(idat, std::string::npos);
    EXPECT_EQ(static_cast<unsigned char>(png[idat + 4 + 2 + 5]), byte) << static_cast<int>(filter);
  }
}

TEST(Png, BottomUpRowsAreFlipped) {
  const int w = 4, h = 3;
  auto px = Noise(w, h, 2);
  int W = 0, H = 0;
  const auto back = DecodePng(EncodePng(px.data(), w, h, /*bottom_up=*/true), W, H);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < 4 * w; ++x) EXPECT_EQ(back[4 * w * y + x], px[4 * w * (h - 1 - y) + x]);
}

TEST(Png, AlphaIsDroppedUnlessKept) {
  std::vector<std::uint8_t> px = {10, 20, 30, 40};
  int W = 0, H = 0;
  EXPECT_EQ(DecodePng(EncodePng(px.data(), 1, 1), W, H), (std::vector<std::uint8_t>{10, 20, 30, 255}));
  PngOptions keep;
  keep.keep_alpha = true;
  EXPECT_EQ(DecodePng(EncodePng(px.data(), 1, 1, false, keep), W, H), px);
}

TEST(Png, BadInputs) {
  std::vector<std::uint8_t> px(16);
  EXPECT_THROW(EncodePng(px.data(), 0, 2), InvalidArgument);
  EXPECT_THROW(EncodePng(px.data(), 2, -1), InvalidArgument);
  EXPECT_THROW(EncodePng(nullptr, 2, 2), InvalidArgument);
  int W = 0, H = 0;
  EXPECT_THROW(DecodePng("not a png", W, H), std::runtime_error);
  const std::string good = EncodePng(px.data(), 2, 2);
  EXPECT_THROW(DecodePng(good.substr(0, good.size() / 2), W, H), std::runtime_error);
}

}  // namespace
}  // namespace chaindyn::render
