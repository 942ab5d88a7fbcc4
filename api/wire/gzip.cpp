// chaindyn/api/wire/gzip.cpp
#include "api/wire/gzip.hpp"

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
  // zlib counts in uInt (32 bits): the input is fed in pieces of at most 1 GiB, and the output
  // room too; deflateBound covers the whole stream.
  constexpr std::size_t kPiece = std::size_t{1} << 30;
  std::size_t fed = 0, written = 0;
  int rc = Z_OK;
  while (rc != Z_STREAM_END) {
    if (z.avail_in == 0 && fed < in.size()) {
      const std::size_t piece = std::min(kPiece, in.size() - fed);
      z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(in.data() + fed));
      z.avail_in = static_cast<uInt>(piece);
      fed += piece;
    }
    const std::size_t room = std::min(kPiece, out.size() - written);
    z.next_out = reinterpret_cast<Bytef*>(out.data() + written);
    z.avail_out = static_cast<uInt>(room);
    rc = deflate(&z, fed == in.size() ? Z_FINISH : Z_NO_FLUSH);
    written += room - z.avail_out;
    if (rc != Z_OK && rc != Z_STREAM_END && rc != Z_BUF_ERROR) break;
    if (rc == Z_BUF_ERROR && room == 0) break;
  }
  deflateEnd(&z);
  if (rc != Z_STREAM_END) throw std::runtime_error("gzip: deflate did not finish");
  out.resize(written);
  return out;
}

struct GunzipStream::State {
  InflateStream s;
};

GunzipStream::GunzipStream() : state_(std::make_unique<State>()) {}
GunzipStream::~GunzipStream() = default;

std::size_t GunzipStream::Inflate(std::string_view& in, char* out, std::size_t room) {
  if (done_ || room == 0) return 0;
  z_stream& z = state_->s.z;
  const std::size_t in_piece = std::min<std::size_t>(in.size(), 1u << 30);
  const std::size_t out_piece = std::min<std::size_t>(room, 1u << 30);
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(in.data()));
  z.avail_in = static_cast<uInt>(in_piece);
  z.next_out = reinterpret_cast<Bytef*>(out);
  z.avail_out = static_cast<uInt>(out_piece);
  const int rc = inflate(&z, Z_NO_FLUSH);
  in.remove_prefix(in_piece - z.avail_in);
  if (rc == Z_STREAM_END) done_ = true;
  else if (rc != Z_OK && rc != Z_BUF_ERROR)
    throw GzipError(false, std::string("the gzip data is malformed: ") + (z.msg ? z.msg : "zlib error"));
  return out_piece - z.avail_out;
}

}  // namespace chaindyn::api
