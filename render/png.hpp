// chaindyn/render/png.hpp — a fast PNG encoder for rendered frames (libpng).
//
// Writes 8-bit RGB (the alpha byte of each RGBA input pixel is dropped: frames are opaque) with
// zlib level 1 and only the SUB row filter: on 640x480 frames ~3 ms and 60-90 KB, against
// ~14 ms at libpng's default level 6 (docs/render.md). Lossless at every level.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace chaindyn::render {

struct PngOptions {
  int level = 1;            // zlib level 0..9
  bool sub_filter_only = true;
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
