// chaindyn/api/wire/writer.cpp — JSON / CBOR / MessagePack emitters.
#include "api/wire/writer.hpp"

#include <charconv>
#include <cctype>
#include <cmath>
#include <cstring>

#include <nlohmann/json.hpp>

namespace chaindyn::api {

Writer::Writer(Format format, std::size_t reserve) : format_(format) { out_.reserve(reserve); }

const char* Writer::content_type() const {
  switch (format_) {
    case Format::kCbor: return "application/cbor";
    case Format::kMsgpack: return "application/msgpack";
    default: return "application/json";
  }
}

void Writer::Head(std::uint8_t major, std::uint64_t n) {
  const auto m = static_cast<char>(major << 5);
  if (n < 24) {
    out_ += static_cast<char>(m | static_cast<char>(n));
  } else if (n <= 0xff) {
    out_ += static_cast<char>(m | 24);
    out_ += static_cast<char>(n);
  } else if (n <= 0xffff) {
    out_ += static_cast<char>(m | 25);
    out_ += static_cast<char>(n >> 8);
    out_ += static_cast<char>(n);
  } else if (n <= 0xffffffffu) {
    out_ += static_cast<char>(m | 26);
    for (int s = 24; s >= 0; s -= 8) out_ += static_cast<char>(n >> s);
  } else {
    out_ += static_cast<char>(m | 27);
    for (int s = 56; s >= 0; s -= 8) out_ += static_cast<char>(n >> s);
  }
}

void Writer::BeforeValue() {
  if (stack_.empty()) return;
  Open& top = stack_.back();
  if (top.object) {
    after_key_ = false;  // the value of a member: Key() did the bookkeeping
    return;
  }
  ++top.count;
  if (format_ == Format::kJson) {
    if (!top.first) out_ += ',';
    top.first = false;
  }
}

void Writer::Begin(bool object, std::size_t n) {
  BeforeValue();
  Open o;
  o.object = object;
  if (format_ == Format::kJson) {
    out_ += object ? '{' : '[';
  } else if (format_ == Format::kCbor) {
    if (n == kUnknown) {
      out_ += static_cast<char>(object ? 0xba : 0x9a);  // map/array with a 4-byte count
      o.header = out_.size();
      o.patch = true;
      out_.append(4, '\0');
    } else {
      Head(object ? 5 : 4, n);
    }
  } else {  // MessagePack
    if (n == kUnknown) {
      out_ += static_cast<char>(object ? 0xdf : 0xdd);  // map32 / array32
      o.header = out_.size();
      o.patch = true;
      out_.append(4, '\0');
    } else if (n < 16) {
      out_ += static_cast<char>((object ? 0x80 : 0x90) | n);
    } else if (n <= 0xffff) {
      out_ += static_cast<char>(object ? 0xde : 0xdc);
      out_ += static_cast<char>(n >> 8);
      out_ += static_cast<char>(n);
    } else {
      out_ += static_cast<char>(object ? 0xdf : 0xdd);
      for (int s = 24; s >= 0; s -= 8) out_ += static_cast<char>(n >> s);
    }
  }
  stack_.push_back(o);
}

void Writer::BeginObject(std::size_t members) { Begin(true, members); }
void Writer::BeginArray(std::size_t items) { Begin(false, items); }

void Writer::End() {
  const Open o = stack_.back();
  stack_.pop_back();
  if (format_ == Format::kJson) {
    out_ += o.object ? '}' : ']';
  } else if (o.patch) {
    for (int i = 0; i < 4; ++i) out_[o.header + i] = static_cast<char>(o.count >> (24 - 8 * i));
  }
}

void Writer::Key(std::string_view key) {
  Open& top = stack_.back();
  ++top.count;
  if (format_ == Format::kJson) {
    if (!top.first) out_ += ',';
    top.first = false;
    String(key);  // as a string (no BeforeValue bookkeeping: top is an object)
    out_ += ':';
  } else {
    String(key);
  }
  after_key_ = true;
}

void Writer::Number(double d) {
  BeforeValue();
  if (format_ == Format::kJson) {
    if (!std::isfinite(d)) {
      out_ += "null";
      return;
    }
    char buf[32];
    auto r = std::to_chars(buf, buf + sizeof buf, d);
    out_.append(buf, static_cast<std::size_t>(r.ptr - buf));
    return;
  }
  std::uint64_t bits;
  std::memcpy(&bits, &d, 8);
  out_ += static_cast<char>(format_ == Format::kCbor ? 0xfb : 0xcb);
  char b[8];
  for (int i = 0; i < 8; ++i) b[i] = static_cast<char>(bits >> (56 - 8 * i));
  out_.append(b, 8);
}

void Writer::Numbers(const double* p, std::size_t n, std::size_t stride) {
  if (typed_arrays_) {
    // Tag 86 (0xd8 0x56), then a byte string of n little-endian doubles.
    BeforeValue();
    out_ += static_cast<char>(0xd8);
    out_ += static_cast<char>(0x56);
    Head(2, 8 * n);
    const std::size_t at = out_.size();
    out_.resize(at + 8 * n);
    auto* b = reinterpret_cast<unsigned char*>(out_.data() + at);
    for (std::size_t i = 0; i < n; ++i, b += 8) {
      std::uint64_t bits;
      std::memcpy(&bits, p + i * stride, 8);
      for (int k = 0; k < 8; ++k) b[k] = static_cast<unsigned char>(bits >> (8 * k));
    }
    return;
  }
  BeginArray(n);
  if (format_ == Format::kJson) {
    // Hot path for big arrays: no per-element bookkeeping.
    char buf[32];
    for (std::size_t i = 0; i < n; ++i) {
      const double d = p[i * stride];
      if (i) out_ += ',';
      if (!std::isfinite(d)) {
        out_ += "null";
        continue;
      }
      auto r = std::to_chars(buf, buf + sizeof buf, d);
      out_.append(buf, static_cast<std::size_t>(r.ptr - buf));
    }
    stack_.back().first = n == 0;
    stack_.back().count = static_cast<std::uint32_t>(n);
  } else {
    for (std::size_t i = 0; i < n; ++i) Number(p[i * stride]);
  }
  End();
}

void Writer::Rows(const MatrixXd& m) {
  BeginArray(static_cast<std::size_t>(m.rows()));
  for (Eigen::Index r = 0; r < m.rows(); ++r) Row(m, r);
  End();
}

void Writer::Rows(const Matrix4d& m) {
  BeginArray(4);
  for (int r = 0; r < 4; ++r) Numbers(m.data() + r, 4, 4);
  End();
}

void Writer::Int(std::int64_t i) {
  BeforeValue();
  if (format_ == Format::kJson) {
    char buf[24];
    auto r = std::to_chars(buf, buf + sizeof buf, i);
    out_.append(buf, static_cast<std::size_t>(r.ptr - buf));
  } else if (format_ == Format::kCbor) {
    if (i >= 0) Head(0, static_cast<std::uint64_t>(i));
    else Head(1, static_cast<std::uint64_t>(-(i + 1)));
  } else {
    if (i >= 0 && i < 128) {
      out_ += static_cast<char>(i);
    } else if (i < 0 && i >= -32) {
      out_ += static_cast<char>(i);
    } else {
      out_ += static_cast<char>(0xd3);  // int64
      for (int s = 56; s >= 0; s -= 8) out_ += static_cast<char>(static_cast<std::uint64_t>(i) >> s);
    }
  }
}

void Writer::Bool(bool b) {
  BeforeValue();
  if (format_ == Format::kJson) out_ += b ? "true" : "false";
  else if (format_ == Format::kCbor) out_ += static_cast<char>(b ? 0xf5 : 0xf4);
  else out_ += static_cast<char>(b ? 0xc3 : 0xc2);
}

void Writer::Null() {
  BeforeValue();
  if (format_ == Format::kJson) out_ += "null";
  else if (format_ == Format::kCbor) out_ += static_cast<char>(0xf6);
  else out_ += static_cast<char>(0xc0);
}

namespace {
// The length of the well-formed UTF-8 sequence starting at s[i] (a byte >= 0x80), or 0 if it is
// not one: no overlong forms, no surrogates (U+D800..U+DFFF), nothing above U+10FFFF.
std::size_t Utf8SequenceLength(std::string_view s, std::size_t i) {
  const auto b = [&](std::size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char c = b(i);
  std::size_t len;
  unsigned char lo = 0x80, hi = 0xBF;  // allowed range of the second byte
  if (c >= 0xC2 && c <= 0xDF) len = 2;
  else if (c >= 0xE0 && c <= 0xEF) {
    len = 3;
    if (c == 0xE0) lo = 0xA0;
    if (c == 0xED) hi = 0x9F;
  } else if (c >= 0xF0 && c <= 0xF4) {
    len = 4;
    if (c == 0xF0) lo = 0x90;
    if (c == 0xF4) hi = 0x8F;
  } else {
    return 0;
  }
  if (i + len > s.size()) return 0;
  if (b(i + 1) < lo || b(i + 1) > hi) return 0;
  for (std::size_t k = 2; k < len; ++k)
    if (b(i + k) < 0x80 || b(i + k) > 0xBF) return 0;
  return len;
}
}  // namespace

void Writer::String(std::string_view s) {
  if (!after_key_ || stack_.empty() || !stack_.back().object) BeforeValue();
  else after_key_ = false;
  if (format_ == Format::kCbor) {
    Head(3, s.size());
    out_.append(s);
    return;
  }
  if (format_ == Format::kMsgpack) {
    const std::size_t n = s.size();
    if (n < 32) {
      out_ += static_cast<char>(0xa0 | n);
    } else if (n <= 0xff) {
      out_ += static_cast<char>(0xd9);
      out_ += static_cast<char>(n);
    } else if (n <= 0xffff) {
      out_ += static_cast<char>(0xda);
      out_ += static_cast<char>(n >> 8);
      out_ += static_cast<char>(n);
    } else {
      out_ += static_cast<char>(0xdb);
      for (int sh = 24; sh >= 0; sh -= 8) out_ += static_cast<char>(n >> sh);
    }
    out_.append(s);
    return;
  }
  out_ += '"';
  std::size_t run = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (c >= 0x80) {
      // JSON text is UTF-8 (RFC 8259): a well-formed sequence passes as is; any other byte
      // (a name echoed from the request may carry anything) becomes U+FFFD, so the answer
      // always parses.
      const std::size_t len = Utf8SequenceLength(s, i);
      if (len > 0) {
        i += len - 1;
        continue;
      }
      out_.append(s.data() + run, i - run);
      run = i + 1;
      out_ += "\\ufffd";
      continue;
    }
    if (c >= 0x20 && c != '"' && c != '\\') continue;
    out_.append(s.data() + run, i - run);
    run = i + 1;
    switch (c) {
      case '"': out_ += "\\\""; break;
      case '\\': out_ += "\\\\"; break;
      case '\n': out_ += "\\n"; break;
      case '\r': out_ += "\\r"; break;
      case '\t': out_ += "\\t"; break;
      default: {
        static const char* hex = "0123456789abcdef";
        out_ += "\\u00";
        out_ += hex[c >> 4];
        out_ += hex[c & 15];
      }
    }
  }
  out_.append(s.data() + run, s.size() - run);
  out_ += '"';
}

void Writer::Json(const nlohmann::json& j) {
  switch (j.type()) {
    case nlohmann::json::value_t::object:
      BeginObject(j.size());
      for (auto it = j.begin(); it != j.end(); ++it) {
        Key(it.key());
        Json(it.value());
      }
      End();
      break;
    case nlohmann::json::value_t::array:
      BeginArray(j.size());
      for (const auto& e : j) Json(e);
      End();
      break;
    case nlohmann::json::value_t::string: String(j.get_ref<const std::string&>()); break;
    case nlohmann::json::value_t::boolean: Bool(j.get<bool>()); break;
    case nlohmann::json::value_t::number_integer: Int(j.get<std::int64_t>()); break;
    case nlohmann::json::value_t::number_unsigned: Int(static_cast<std::int64_t>(j.get<std::uint64_t>())); break;
    case nlohmann::json::value_t::number_float: Number(j.get<double>()); break;
    default: Null(); break;
  }
}

bool FormatFromMediaType(std::string_view mt, Format& format) {
  const auto semi = mt.find(';');
  if (semi != std::string_view::npos) mt = mt.substr(0, semi);
  while (!mt.empty() && mt.back() == ' ') mt.remove_suffix(1);
  while (!mt.empty() && mt.front() == ' ') mt.remove_prefix(1);
  auto eq = [&](std::string_view a) {
    if (a.size() != mt.size()) return false;
    for (std::size_t i = 0; i < a.size(); ++i)
      if (std::tolower(static_cast<unsigned char>(mt[i])) != a[i]) return false;
    return true;
  };
  if (eq("application/json") || eq("application/problem+json") || eq("text/json")) {
    format = Format::kJson;
    return true;
  }
  if (eq("application/cbor")) {
    format = Format::kCbor;
    return true;
  }
  if (eq("application/msgpack") || eq("application/x-msgpack") || eq("application/vnd.msgpack")) {
    format = Format::kMsgpack;
    return true;
  }
  return false;
}

}  // namespace chaindyn::api
