// chaindyn/api/wire/writer.hpp — one streaming writer for the three response formats.
//
// JSON numbers are written with std::to_chars (shortest text that round-trips to the same
// double), so a 10,000 x 7 trajectory is written without building a tree first. CBOR and
// MessagePack containers whose size is not given up front get a 4-byte count that End()
// patches (valid, if not the shortest, encoding). Non-finite doubles become null in JSON
// (they are never part of a successful answer; see docs/api.md). With typed arrays on, CBOR
// writes every Numbers() array as an RFC 8746 typed array (tag 86: float64, little endian).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "api/wire/value.hpp"
#include "core/types.hpp"

namespace chaindyn::api {

class Writer {
 public:
  static constexpr std::size_t kUnknown = static_cast<std::size_t>(-1);

  explicit Writer(Format format, std::size_t reserve = 256);

  Format format() const { return format_; }
  // CBOR only (the other formats ignore it): Numbers() arrays as tag 86 typed arrays.
  void set_typed_arrays(bool on) { typed_arrays_ = on && format_ == Format::kCbor; }
  const char* content_type() const;

  void BeginObject(std::size_t members = kUnknown);
  void BeginArray(std::size_t items = kUnknown);
  void End();
  void Key(std::string_view key);

  void Number(double d);
  void Int(std::int64_t i);
  void Bool(bool b);
  void Null();
  void String(std::string_view s);

  // [x0, x1, ...] of n doubles p[0], p[stride], ...
  void Numbers(const double* p, std::size_t n, std::size_t stride = 1);
  void Vector(const VectorXd& v) { Numbers(v.data(), static_cast<std::size_t>(v.size())); }
  template <int N>
  void Vector(const Eigen::Matrix<double, N, 1>& v) { Numbers(v.data(), N); }
  // A matrix as an array of its rows (row-major nested arrays).
  void Rows(const MatrixXd& m);
  void Rows(const Matrix4d& m);
  // Row r of m as an array.
  void Row(const MatrixXd& m, Eigen::Index r) {
    Numbers(m.data() + r, static_cast<std::size_t>(m.cols()), static_cast<std::size_t>(m.rows()));
  }
  // Embeds a nlohmann tree (for the small documents: robot descriptions, OpenAPI).
  void Json(const nlohmann::json& j);

  // Shorthands for members.
  void Member(std::string_view key, double d) { Key(key); Number(d); }
  void Member(std::string_view key, std::string_view s) { Key(key); String(s); }
  void Member(std::string_view key, const char* s) { Key(key); String(s); }
  void MemberInt(std::string_view key, std::int64_t i) { Key(key); Int(i); }
  void MemberBool(std::string_view key, bool b) { Key(key); Bool(b); }

  std::string& buffer() { return out_; }
  std::string Take() { return std::move(out_); }

 private:
  void BeforeValue();
  void Head(std::uint8_t major, std::uint64_t n);  // CBOR major type + argument
  void Begin(bool object, std::size_t n);
  struct Open {
    std::size_t header = 0;  // offset of the patchable 4-byte count (binary, unknown size)
    std::uint32_t count = 0;
    bool object = false;
    bool patch = false;
    bool first = true;
  };
  Format format_;
  std::string out_;
  std::vector<Open> stack_;
  bool after_key_ = false;
  bool typed_arrays_ = false;
};

// The Format for a media type (application/json, application/cbor, application/msgpack,
// application/x-msgpack, application/vnd.msgpack); false if not one of them.
bool FormatFromMediaType(std::string_view media_type, Format& format);

}  // namespace chaindyn::api
