// The caption: the time's text, glyphs drawn where asked and only there, clipping.
#include "render/caption.hpp"

#include <gtest/gtest.h>

#include <vector>

namespace chaindyn::render {
namespace {

TEST(Caption, TimeHasTwoDecimals) {
  EXPECT_EQ(TimeCaption(1.2), "t = 1.20 s");
  EXPECT_EQ(TimeCaption(0), "t = 0.00 s");
  EXPECT_EQ(TimeCaption(12.345), "t = 12.35 s");
}

TEST(Caption, SizeFollowsTheTextAndTheScale) {
  EXPECT_EQ(CaptionWidth("t = 1.20 s", 1), 10 * 6 - 1);
  EXPECT_EQ(CaptionWidth("ab", 3), 2 * 6 * 3 - 3);
  EXPECT_EQ(CaptionHeight(2), 14);
}

// Ink pixels (darker than the plate) per column of a w x h top-down image.
std::vector<int> InkColumns(const std::vector<std::uint8_t>& img, int w, int h) {
  std::vector<int> cols(w, 0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) cols[x] += img[4 * (y * w + x)] < 100;
  return cols;
}

TEST(Caption, GlyphsLandInTheirCellsAndNowhereElse) {
  const int w = 80, h = 30;
  std::vector<std::uint8_t> img(4 * w * h, 255);
  const std::uint8_t ink[3] = {0, 0, 0}, plate[3] = {255, 255, 255};
  DrawCaption(img.data(), w, h, false, 10, 10, 1, "1-8", ink, plate);
  const std::vector<int> cols = InkColumns(img, w, h);
  // "1": its stem is column 2 of cell 0 (x = 12) over the 7 rows, the foot spans 3 columns
  EXPECT_EQ(cols[12], 7);
  EXPECT_EQ(cols[11], 2);  // the flag and the foot
  // "-": one row of 5 in cell 1 (x = 16..20); "8" in cell 2 (x = 22..26): columns 22 and 26 have 4 each
  for (int x = 16; x <= 20; ++x) EXPECT_EQ(cols[x], 1) << x;
  EXPECT_EQ(cols[22], 4);
  EXPECT_EQ(cols[26], 4);
  // nothing outside the text's box
  for (int x = 0; x < w; ++x)
    if (x < 10 || x > 26) {
      EXPECT_EQ(cols[x], 0) << x;
    }
}

TEST(Caption, BottomUpRowsAreFlippedAndTheImageClips) {
  const int w = 20, h = 12;
  std::vector<std::uint8_t> top(4 * w * h, 200), bottom(4 * w * h, 200);
  const std::uint8_t ink[3] = {0, 0, 0}, plate[3] = {200, 200, 200};
  DrawCaption(top.data(), w, h, false, 2, 2, 1, "7", ink, plate);
  DrawCaption(bottom.data(), w, h, true, 2, 2, 1, "7", ink, plate);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) EXPECT_EQ(top[4 * (y * w + x)], bottom[4 * ((h - 1 - y) * w + x)]);
  // text past every edge: no write outside the buffer (ASan would see it), no crash
  DrawCaption(top.data(), w, h, false, -30, -30, 4, "t = 99.99 s", ink, plate);
  DrawCaption(top.data(), w, h, false, 15, 10, 4, "t = 99.99 s", ink, plate);
}

}  // namespace
}  // namespace chaindyn::render
