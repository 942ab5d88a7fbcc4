// chaindyn/api/gzip.cpp
#include "api/gzip.hpp"

#include <zlib.h>

#include <algorithm>
#include <memory>

namespace chaindyn::api {

namespace {

// zlib's window bits for the gzip wrapper (RFC 1952) rather than zlib's own (RFC 1950).
constexpr int kGzipWindowBits = 16 + MAX_WBITS;

struct InflateStream {
  z_stream z{};
  InflateStream() {
    if (inflateInit2(&z, kGzipWindowBits) != Z_OK) throw std::bad_alloc();
  }
  ~InflateStream() { inflateEnd(&z); }
};

}  // namespace

std::string Gunzip(std::string_view in, std::size_t max_size) {
  InflateStream s;
  s.z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(in.data()));
  s.z.avail_in = static_cast<uInt>(in.size());
  std::string out;
  // A first guess of 4x the input (JSON of numbers inflates 2-3x); grows by doubling, capped.
  out.resize(std::min<std::size_t>(std::max<std::size_t>(4 * in.size(), 4096), max_size + 1));
  std::size_t used = 0;
  while (true) {
    if (used == out.size()) {
      if (out.size() > max_size)
        throw GzipError(true, "the body inflates to more than " + std::to_string(max_size) + " bytes");
      out.resize(std::min<std::size_t>(2 * out.size(), max_size + 1));
    }
    const std::size_t room = std::min<std::size_t>(out.size() - used, 1u << 30);
    s.z.next_out = reinterpret_cast<Bytef*>(out.data() + used);
    s.z.avail_out = static_cast<uInt>(room);
    const int rc = inflate(&s.z, Z_NO_FLUSH);
    used += room - s.z.avail_out;
    if (used > max_size)
      throw GzipError(true, "the body inflates to more than " + std::to_string(max_size) + " bytes");
    if (rc == Z_STREAM_END) break;
    if (rc == Z_BUF_ERROR && s.z.avail_in == 0)
      throw GzipError(false, "the gzip data is truncated (" + std::to_string(in.size()) + " bytes)");
    if (rc != Z_OK && rc != Z_BUF_ERROR)
      throw GzipError(false, std::string("the gzip data is malformed: ") + (s.z.msg ? s.z.msg : "zlib error"));
  }
  if (s.z.avail_in != 0)
    throw GzipError(false, std::to_string(s.z.avail_in) + " bytes follow the gzip data");
  out.resize(used);
  return out;
}

std::string Gzip(std::string_view in, int level) {
  z_stream z{};
  if (deflateInit2(&z, level, Z_DEFLATED, kGzipWindowBits, 8, Z_DEFAULT_STRATEGY) != Z_OK) throw std::bad_alloc();
  std::string out(deflateBound(&z, static_cast<uLong>(in.size())), '\0');
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(in.data()));
  z.avail_in = static_cast<uInt>(in.size());
  z.next_out = reinterpret_cast<Bytef*>(out.data());
  z.avail_out = static_cast<uInt>(out.size());
  const int rc = deflate(&z, Z_FINISH);
  out.resize(out.size() - z.avail_out);
  deflateEnd(&z);
  if (rc != Z_STREAM_END) throw std::runtime_error("gzip: deflate did not finish");
  return out;
}

}  // namespace chaindyn::api
