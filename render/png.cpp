#include "render/png.hpp"

#include <png.h>

#include <cstring>
#include <stdexcept>

#include "core/types.hpp"

namespace chaindyn::render {
namespace {

void Append(png_structp png, png_bytep data, png_size_t n) {
  auto* out = static_cast<std::string*>(png_get_io_ptr(png));
  out->append(reinterpret_cast<const char*>(data), n);
}
void NoFlush(png_structp) {}

struct Reader {
  const std::string* in;
  size_t pos = 0;
};
void Read(png_structp png, png_bytep data, png_size_t n) {
  auto* r = static_cast<Reader*>(png_get_io_ptr(png));
  if (r->pos + n > r->in->size()) png_error(png, "truncated PNG");
  std::memcpy(data, r->in->data() + r->pos, n);
  r->pos += n;
}

}  // namespace

std::string EncodePng(const std::uint8_t* rgba, int width, int height, bool bottom_up, const PngOptions& options) {
  if (width <= 0) throw InvalidArgument("width", "width must be positive");
  if (height <= 0) throw InvalidArgument("height", "height must be positive");
  if (!rgba) throw InvalidArgument("rgba", "no pixels");
  std::string out;
  out.reserve(static_cast<size_t>(width) * height / 4 + 1024);
  // libpng reports errors by longjmp back to the setjmp below (no C++ exception crosses its C
  // frames); with valid sizes the only possible errors are allocation failures.
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  if (!png) throw std::runtime_error("libpng: cannot create write struct");
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_write_struct(&png, nullptr);
    throw std::runtime_error("libpng: cannot create info struct");
  }
  std::vector<png_bytep> rows(static_cast<size_t>(height));
  const size_t stride = static_cast<size_t>(width) * 4;
  for (int y = 0; y < height; ++y)
    rows[y] = const_cast<png_bytep>(rgba + stride * static_cast<size_t>(bottom_up ? height - 1 - y : y));
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    throw std::runtime_error("libpng: encoding failed");
  }
  png_set_write_fn(png, &out, Append, NoFlush);
  png_set_compression_level(png, options.level);
  if (options.filter != PngFilter::kAdaptive)
    png_set_filter(png, PNG_FILTER_TYPE_BASE, options.filter == PngFilter::kSub ? PNG_FILTER_SUB : PNG_FILTER_NONE);
  png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), 8,
               options.keep_alpha ? PNG_COLOR_TYPE_RGBA : PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_BASE, PNG_FILTER_TYPE_BASE);
  png_write_info(png, info);
  if (!options.keep_alpha) png_set_filler(png, 0, PNG_FILLER_AFTER);  // input has a 4th byte to drop
  png_write_image(png, rows.data());
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return out;
}

std::vector<std::uint8_t> DecodePng(const std::string& data, int& width, int& height) {
  if (data.size() < 8 || png_sig_cmp(reinterpret_cast<png_const_bytep>(data.data()), 0, 8) != 0)
    throw std::runtime_error("not a PNG");
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  if (!png) throw std::runtime_error("libpng: cannot create read struct");
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_read_struct(&png, nullptr, nullptr);
    throw std::runtime_error("libpng: cannot create info struct");
  }
  std::vector<std::uint8_t> out;
  std::vector<png_bytep> rows;
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    throw std::runtime_error("libpng: decoding failed");
  }
  Reader reader{&data, 0};
  png_set_read_fn(png, &reader, Read);
  png_read_info(png, info);
  const png_uint_32 w = png_get_image_width(png, info), h = png_get_image_height(png, info);
  if (w == 0 || h == 0 || w > 16384 || h > 16384) png_error(png, "unsupported size");
  png_set_expand(png);
  png_set_strip_16(png);
  png_set_gray_to_rgb(png);
  png_set_add_alpha(png, 0xff, PNG_FILLER_AFTER);
  png_read_update_info(png, info);
  if (png_get_rowbytes(png, info) != 4 * static_cast<size_t>(w)) png_error(png, "unexpected row size");
  out.resize(4 * static_cast<size_t>(w) * h);
  rows.resize(h);
  for (png_uint_32 y = 0; y < h; ++y) rows[y] = out.data() + 4 * static_cast<size_t>(w) * y;
  png_read_image(png, rows.data());
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  width = static_cast<int>(w);
  height = static_cast<int>(h);
  return out;
}

}  // namespace chaindyn::render
