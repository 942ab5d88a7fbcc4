// chaindyn/render/png.hpp — a fast PNG encoder for rendered frames (libpng).
//
// Writes 8-bit RGB (the alpha byte of each RGBA input pixel is dropped: frames are opaque) with
// zlib level 1 and no row filter. Rendered frames are large flat-shaded areas: deflate's matches
// take runs of equal pixels as well raw as filtered, so filter "none" is both the fastest and,
// on every bundled robot's picture, the smallest (SUB: +1-17 % bytes and +25 % time; libpng's
// adaptive choice is slower still). A Panda 640x480 frame: ~2.2 ms and ~40 KB, against ~14 ms
// at libpng's default level 6 (docs/render.md). Lossless at every level and filter.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace chaindyn::render {

// The PNG row filter applied to every row (kAdaptive: libpng chooses per row).
enum class PngFilter { kNone, kSub, kAdaptive };

struct PngOptions {
  int level = 1;            // zlib level 0..9
  PngFilter filter = PngFilter::kNone;
  bool keep_alpha = false;  // true: write RGBA
};

// rgba: width*height*4 bytes, rows top to bottom (or bottom to top with bottom_up = true).
// Throws InvalidArgument("width"/"height"/"rgba") on bad sizes, std::runtime_error on libpng errors.
std::string EncodePng(const std::uint8_t* rgba, int width, int height, bool bottom_up = false,
                      const PngOptions& options = {});

// Decodes an 8-bit RGB/RGBA/grey PNG into RGBA rows top to bottom (for tests and goldens).
// Throws std::runtime_error on anything else.
std::vector<std::uint8_t> DecodePng(const std::string& png, int& width, int& height);

}  // namespace chaindyn::render
