// chaindyn/api/wire/gzip.hpp — the gzip coding (RFC 1952) of request bodies and answers, with zlib.
//
// Gunzip inflates into at most `max_size` bytes and stops there: a small body that inflates to
// gigabytes (a "gzip bomb") costs no more memory than the body limit allows.
#pragma once

#include <cstddef>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>

namespace chaindyn::api {

class GzipError : public std::runtime_error {
 public:
  GzipError(bool too_large, const std::string& what) : std::runtime_error(what), too_large_(too_large) {}
  // True when the data is valid so far but inflates to more than max_size bytes.
  bool too_large() const noexcept { return too_large_; }

 private:
  bool too_large_;
};

// The inflated bytes of one gzip member `in` (nothing may follow it). Throws GzipError.
std::string Gunzip(std::string_view in, std::size_t max_size);

// `in` as one gzip member at zlib's compression `level` (1 fastest .. 9 smallest).
std::string Gzip(std::string_view in, int level = 6);

// One gzip member inflated piece by piece (a stored answer streamed to a client that does not
// accept gzip): memory stays at zlib's window whatever the member's size.
class GunzipStream {
 public:
  GunzipStream();
  ~GunzipStream();
  GunzipStream(const GunzipStream&) = delete;
  GunzipStream& operator=(const GunzipStream&) = delete;

  // Inflates from `in` (which it advances past what it used) into out[0, room); returns the
  // bytes written. Throws GzipError on malformed data.
  std::size_t Inflate(std::string_view& in, char* out, std::size_t room);
  // The member's end was reached.
  bool done() const { return done_; }

 private:
  struct State;
  std::unique_ptr<State> state_;
  bool done_ = false;
};

}  // namespace chaindyn::api
