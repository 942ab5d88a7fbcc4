// chaindyn/api/wire/value.cpp — decoders for JSON (RFC 8259), CBOR (RFC 8949) and MessagePack into
// the arena-backed Value tree. Recursive descent bounded by max_depth; every length read from
// the wire is checked against the bytes that remain, so no input can make us allocate more
// than a small multiple of the body size.
#include "api/wire/value.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>

namespace chaindyn::api {

const char* KindName(Kind k) {
  switch (k) {
    case Kind::kNull: return "null";
    case Kind::kBool: return "boolean";
    case Kind::kNumber: return "number";
    case Kind::kString: return "string";
    case Kind::kArray: return "array";
    case Kind::kObject: return "object";
  }
  return "?";
}

const Value* Value::find(std::string_view key) const {
  if (kind != Kind::kObject) return nullptr;
  const Member* m = members();
  for (std::uint32_t i = 0; i < size; ++i)
    if (m[i].key == key) return &m[i].value;
  return nullptr;
}

namespace {
// Past 16 levels, or for a key longer than 128 bytes, the pointer is given up: it becomes "#"
// (not a JSON pointer; Call::Body() answers "" for it, the document), so a hostile document
// cannot make building the pointer cost more than decoding it did.
bool GivesUpPointer(std::string& pointer, std::size_t key_size) {
  if (!pointer.empty() && pointer[0] != '/') return true;
  if (key_size > 128 || std::count(pointer.begin(), pointer.end(), '/') >= 16) {
    pointer = "#";
    return true;
  }
  return false;
}
}  // namespace

void DecodeError::PrependKey(std::string_view key) {
  if (GivesUpPointer(pointer_, key.size())) return;
  std::string token = "/";
  for (char c : key) {
    if (c == '~') token += "~0";
    else if (c == '/') token += "~1";
    else token += c;
  }
  token += pointer_;
  pointer_ = std::move(token);
}

void DecodeError::PrependIndex(std::size_t index) {
  if (GivesUpPointer(pointer_, 0)) return;
  std::string token = "/";
  token += std::to_string(index);
  token += pointer_;
  pointer_ = std::move(token);
}

void* Document::AllocateBytes(std::size_t bytes, std::size_t align) {
  if (bytes == 0) return nullptr;
  if (!chunks_.empty()) {
    Chunk& c = chunks_.back();
    std::size_t at = (c.used + align - 1) & ~(align - 1);
    if (at + bytes <= c.size) {
      c.used = at + bytes;
      return c.data.get() + at;
    }
  }
  const std::size_t last = chunks_.empty() ? 0 : chunks_.back().size;
  std::size_t size = std::max<std::size_t>({std::size_t{16} << 10, bytes + align, last * 2});
  size = std::min<std::size_t>(size, std::max<std::size_t>(bytes + align, std::size_t{8} << 20));
  Charge(size);
  Chunk c;
  c.data.reset(new unsigned char[size]);  // operator new[] aligns for max_align_t
  c.size = size;
  c.used = bytes;
  chunks_.push_back(std::move(c));
  return chunks_.back().data.get();
}

char* Document::CopyString(std::string_view s) {
  char* p = Allocate<char>(s.size());
  if (!s.empty()) std::memcpy(p, s.data(), s.size());
  return p;
}

namespace {

// A key that occurs twice among m[0..n), or nullptr. Quadratic for small objects, sorted
// otherwise, so a hostile object with 10^5 keys stays cheap.
const std::string_view* DuplicateKey(const Member* m, std::size_t n) {
  static thread_local std::string_view found;
  if (n <= 16) {
    for (std::size_t i = 1; i < n; ++i)
      for (std::size_t j = 0; j < i; ++j)
        if (m[i].key == m[j].key) return &(found = m[i].key);
    return nullptr;
  }
  std::vector<std::string_view> keys(n);
  for (std::size_t i = 0; i < n; ++i) keys[i] = m[i].key;
  std::sort(keys.begin(), keys.end());
  for (std::size_t i = 1; i < n; ++i)
    if (keys[i] == keys[i - 1]) return &(found = keys[i]);
  return nullptr;
}

// ------------------------------------------------------------------------------- JSON ----
// "unexpected character 'x'", or for a byte that is not printable ASCII its value in hex
// ("unexpected byte 0xef"), so that a stray byte order mark or binary body is recognisable.
std::string UnexpectedByte(char c) {
  if (c >= 32 && c < 127) return std::string("unexpected character '") + c + "'";
  char text[40];
  std::snprintf(text, sizeof text, "unexpected byte 0x%02x", static_cast<unsigned char>(c));
  return text;
}

class JsonParser {
 public:
  JsonParser(std::string_view s, Document& doc, int max_depth) : s_(s), doc_(doc), max_depth_(max_depth) {}

  Value Run() {
    SkipWs();
    Value v = ParseValue(0);
    SkipWs();
    if (pos_ != s_.size()) Fail("unexpected data after the JSON value");
    return v;
  }

 private:
  [[noreturn]] void Fail(const std::string& what) const {
    throw DecodeError(pos_, "malformed JSON at byte " + std::to_string(pos_) + ": " + what);
  }
  void SkipWs() {
    while (pos_ < s_.size()) {
      const char c = s_[pos_];
      if (c != ' ' && c != '\n' && c != '\r' && c != '\t') break;
      ++pos_;
    }
  }
  bool Eof() const { return pos_ >= s_.size(); }

  Value ParseValue(int depth) {
    if (Eof()) Fail("unexpected end of input");
    const char c = s_[pos_];
    Value v;
    switch (c) {
      case '{': return ParseObject(depth + 1);
      case '[': return ParseArray(depth + 1);
      case '"': {
        v.kind = Kind::kString;
        std::string_view str = ParseString();
        v.ptr = str.data();
        v.size = static_cast<std::uint32_t>(str.size());
        return v;
      }
      case 't': Literal("true"); v.kind = Kind::kBool; v.boolean = true; return v;
      case 'f': Literal("false"); v.kind = Kind::kBool; return v;
      case 'n': Literal("null"); return v;
      default:
        if (c == '-' || (c >= '0' && c <= '9')) return ParseNumber();
        Fail(UnexpectedByte(c));
    }
  }

  void Literal(std::string_view word) {
    if (s_.substr(pos_, word.size()) != word) Fail("invalid literal");
    pos_ += word.size();
  }

  Value ParseNumber() {
    const std::size_t start = pos_;
    bool integral = true;
    if (s_[pos_] == '-') ++pos_;
    if (Eof()) Fail("invalid number");
    if (s_[pos_] == '0') {
      ++pos_;
    } else if (s_[pos_] >= '1' && s_[pos_] <= '9') {
      while (!Eof() && s_[pos_] >= '0' && s_[pos_] <= '9') ++pos_;
    } else {
      Fail("invalid number");
    }
    if (!Eof() && s_[pos_] == '.') {
      integral = false;
      ++pos_;
      if (Eof() || s_[pos_] < '0' || s_[pos_] > '9') Fail("invalid number: digits expected after '.'");
      while (!Eof() && s_[pos_] >= '0' && s_[pos_] <= '9') ++pos_;
    }
    if (!Eof() && (s_[pos_] == 'e' || s_[pos_] == 'E')) {
      integral = false;
      ++pos_;
      if (!Eof() && (s_[pos_] == '+' || s_[pos_] == '-')) ++pos_;
      if (Eof() || s_[pos_] < '0' || s_[pos_] > '9') Fail("invalid number: digits expected in the exponent");
      while (!Eof() && s_[pos_] >= '0' && s_[pos_] <= '9') ++pos_;
    }
    Value v;
    v.kind = Kind::kNumber;
    v.integral = integral;
    const char* first = s_.data() + start;
    const char* last = s_.data() + pos_;
    auto [ptr, ec] = std::from_chars(first, last, v.number);
    if (ec == std::errc::result_out_of_range) {
      // Underflow to a subnormal/zero is harmless; overflow is not a finite number.
      const std::string_view text(first, static_cast<std::size_t>(last - first));
      const auto e = text.find_first_of("eE");
      if (e != std::string_view::npos && text.find('-', e) != std::string_view::npos) {
        v.number = 0;
      } else {
        pos_ = start;
        Fail("number out of the range of a double");
      }
    } else if (ec != std::errc() || ptr != last) {
      pos_ = start;
      Fail("invalid number");
    }
    return v;
  }

  static void AppendUtf8(std::string& out, std::uint32_t cp) {
    if (cp < 0x80) {
      out += static_cast<char>(cp);
    } else if (cp < 0x800) {
      out += static_cast<char>(0xC0 | (cp >> 6));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    } else if (cp < 0x10000) {
      out += static_cast<char>(0xE0 | (cp >> 12));
      out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    } else {
      out += static_cast<char>(0xF0 | (cp >> 18));
      out += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
      out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    }
  }

  std::uint32_t Hex4() {
    if (pos_ + 4 > s_.size()) Fail("truncated \\u escape");
    std::uint32_t v = 0;
    for (int i = 0; i < 4; ++i) {
      const char c = s_[pos_++];
      v <<= 4;
      if (c >= '0' && c <= '9') v |= static_cast<std::uint32_t>(c - '0');
      else if (c >= 'a' && c <= 'f') v |= static_cast<std::uint32_t>(c - 'a' + 10);
      else if (c >= 'A' && c <= 'F') v |= static_cast<std::uint32_t>(c - 'A' + 10);
      else Fail("invalid \\u escape");
    }
    return v;
  }

  // Returns a view of the decoded string (into the body when it has no escapes).
  std::string_view ParseString() {
    ++pos_;  // opening quote
    const std::size_t start = pos_;
    while (pos_ < s_.size()) {
      const unsigned char c = static_cast<unsigned char>(s_[pos_]);
      if (c == '"') {
        std::string_view out = s_.substr(start, pos_ - start);
        ++pos_;
        return out;
      }
      if (c == '\\') break;
      if (c < 0x20) Fail("control character in a string");
      ++pos_;
    }
    if (Eof()) Fail("unterminated string");
    std::string out(s_.substr(start, pos_ - start));
    while (true) {
      if (Eof()) Fail("unterminated string");
      const unsigned char c = static_cast<unsigned char>(s_[pos_]);
      if (c == '"') {
        ++pos_;
        break;
      }
      if (c < 0x20) Fail("control character in a string");
      if (c != '\\') {
        out += static_cast<char>(c);
        ++pos_;
        continue;
      }
      ++pos_;
      if (Eof()) Fail("unterminated escape");
      const char e = s_[pos_++];
      switch (e) {
        case '"': out += '"'; break;
        case '\\': out += '\\'; break;
        case '/': out += '/'; break;
        case 'b': out += '\b'; break;
        case 'f': out += '\f'; break;
        case 'n': out += '\n'; break;
        case 'r': out += '\r'; break;
        case 't': out += '\t'; break;
        case 'u': {
          std::uint32_t cp = Hex4();
          if (cp >= 0xD800 && cp <= 0xDBFF) {
            if (pos_ + 2 > s_.size() || s_[pos_] != '\\' || s_[pos_ + 1] != 'u') Fail("unpaired surrogate");
            pos_ += 2;
            const std::uint32_t lo = Hex4();
            if (lo < 0xDC00 || lo > 0xDFFF) Fail("invalid surrogate pair");
            cp = 0x10000 + ((cp - 0xD800) << 10) + (lo - 0xDC00);
          } else if (cp >= 0xDC00 && cp <= 0xDFFF) {
            Fail("unpaired surrogate");
          }
          AppendUtf8(out, cp);
          break;
        }
        default: Fail("invalid escape");
      }
    }
    return {doc_.CopyString(out), out.size()};
  }

  std::vector<Value>& Items(int depth) {
    if (static_cast<int>(items_.size()) <= depth) items_.resize(depth + 1);
    items_[depth].clear();
    return items_[depth];
  }
  std::vector<Member>& Members(int depth) {
    if (static_cast<int>(members_.size()) <= depth) members_.resize(depth + 1);
    members_[depth].clear();
    return members_[depth];
  }

  Value ParseArray(int depth) {
    if (depth > max_depth_) Fail("nesting deeper than " + std::to_string(max_depth_));
    ++pos_;
    Items(depth);
    SkipWs();
    if (!Eof() && s_[pos_] == ']') {
      ++pos_;
    } else {
      while (true) {
        SkipWs();
        Value item;
        try {
          item = ParseValue(depth);
        } catch (DecodeError& e) {
          e.PrependIndex(items_[depth].size());
          throw;
        }
        doc_.Charge(sizeof(Value));     // the scratch holds it until the array is done
        items_[depth].push_back(item);  // re-index: the recursion may have grown items_
        SkipWs();
        if (Eof()) Fail("unterminated array");
        if (s_[pos_] == ',') {
          ++pos_;
          continue;
        }
        if (s_[pos_] == ']') {
          ++pos_;
          break;
        }
        Fail("',' or ']' expected");
      }
    }
    std::vector<Value>& done = items_[depth];
    Value v;
    v.kind = Kind::kArray;
    v.size = static_cast<std::uint32_t>(done.size());
    Value* out = doc_.Allocate<Value>(done.size());
    if (!done.empty()) std::memcpy(static_cast<void*>(out), done.data(), done.size() * sizeof(Value));
    v.ptr = out;
    return v;
  }

  Value ParseObject(int depth) {
    if (depth > max_depth_) Fail("nesting deeper than " + std::to_string(max_depth_));
    ++pos_;
    Members(depth);
    SkipWs();
    if (!Eof() && s_[pos_] == '}') {
      ++pos_;
    } else {
      while (true) {
        SkipWs();
        if (Eof() || s_[pos_] != '"') Fail("object key (a string) expected");
        const std::string_view key = ParseString();
        SkipWs();
        if (Eof() || s_[pos_] != ':') Fail("':' expected");
        ++pos_;
        SkipWs();
        Value item;
        try {
          item = ParseValue(depth);
        } catch (DecodeError& e) {
          e.PrependKey(key);
          throw;
        }
        doc_.Charge(sizeof(Member));
        members_[depth].push_back(Member{key, item});
        SkipWs();
        if (Eof()) Fail("unterminated object");
        if (s_[pos_] == ',') {
          ++pos_;
          continue;
        }
        if (s_[pos_] == '}') {
          ++pos_;
          break;
        }
        Fail("',' or '}' expected");
      }
    }
    std::vector<Member>& done = members_[depth];
    if (const auto* dup = DuplicateKey(done.data(), done.size())) Fail("duplicate key \"" + std::string(*dup) + "\"");
    Value v;
    v.kind = Kind::kObject;
    v.size = static_cast<std::uint32_t>(done.size());
    Member* out = doc_.Allocate<Member>(done.size());
    for (std::size_t i = 0; i < done.size(); ++i) new (out + i) Member(done[i]);
    v.ptr = out;
    return v;
  }

  std::string_view s_;
  Document& doc_;
  int max_depth_;
  std::size_t pos_ = 0;
  std::vector<std::vector<Value>> items_;
  std::vector<std::vector<Member>> members_;
};

// ------------------------------------------------------------------ binary base class ----
class BinaryReader {
 protected:
  BinaryReader(std::string_view s, Document& doc, int max_depth, const char* name)
      : s_(s), doc_(doc), max_depth_(max_depth), name_(name) {}

  [[noreturn]] void Fail(const std::string& what) const {
    throw DecodeError(pos_, std::string("malformed ") + name_ + " at byte " + std::to_string(pos_) + ": " + what);
  }
  std::size_t Remaining() const { return s_.size() - pos_; }
  std::uint8_t Byte() {
    if (pos_ >= s_.size()) Fail("unexpected end of input");
    return static_cast<std::uint8_t>(s_[pos_++]);
  }
  std::uint64_t BigEndian(int bytes) {
    if (Remaining() < static_cast<std::size_t>(bytes)) Fail("unexpected end of input");
    std::uint64_t v = 0;
    for (int i = 0; i < bytes; ++i) v = (v << 8) | static_cast<std::uint8_t>(s_[pos_++]);
    return v;
  }
  double Float32() {
    const auto bits = static_cast<std::uint32_t>(BigEndian(4));
    float f;
    std::memcpy(&f, &bits, 4);
    return f;
  }
  double Float64() {
    const std::uint64_t bits = BigEndian(8);
    double d;
    std::memcpy(&d, &bits, 8);
    return d;
  }
  Value Text(std::uint64_t len) {
    if (len > Remaining()) Fail("string longer than the remaining input");
    Value v;
    v.kind = Kind::kString;
    v.ptr = s_.data() + pos_;
    v.size = static_cast<std::uint32_t>(len);
    pos_ += len;
    return v;
  }
  static Value Number(double d, bool integral) {
    Value v;
    v.kind = Kind::kNumber;
    v.number = d;
    v.integral = integral;
    return v;
  }
  void CheckCount(std::uint64_t n) const {
    // Every element takes at least one byte: a count beyond the input is a lie.
    if (n > Remaining()) Fail("container count larger than the remaining input");
  }

  std::string_view s_;
  Document& doc_;
  int max_depth_;
  const char* name_;
  std::size_t pos_ = 0;
};

// ------------------------------------------------------------------------------- CBOR ----
class CborParser : BinaryReader {
 public:
  CborParser(std::string_view s, Document& doc, int max_depth) : BinaryReader(s, doc, max_depth, "CBOR") {}
  Value Run() {
    Value v = Item(0, false);
    if (pos_ != s_.size()) Fail("unexpected data after the CBOR item");
    return v;
  }

 private:
  std::uint64_t Argument(std::uint8_t ai) {
    if (ai < 24) return ai;
    if (ai == 24) return BigEndian(1);
    if (ai == 25) return BigEndian(2);
    if (ai == 26) return BigEndian(4);
    if (ai == 27) return BigEndian(8);
    Fail("invalid additional information");
  }
  static double Half(std::uint16_t h) {
    const int e = (h >> 10) & 0x1f;
    const int m = h & 0x3ff;
    double val;
    if (e == 0) val = std::ldexp(m, -24);
    else if (e != 31) val = std::ldexp(m + 1024, e - 25);
    else val = m == 0 ? INFINITY : NAN;
    return (h & 0x8000) ? -val : val;
  }
  bool AtBreak() const { return pos_ < s_.size() && static_cast<std::uint8_t>(s_[pos_]) == 0xff; }

  // One key (a text string) and its value.
  Member MapEntry(int depth) {
    const Value k = Item(depth + 1, false);
    if (!k.is_string()) Fail("map keys must be text strings");
    try {
      return Member{k.str(), Item(depth + 1, false)};
    } catch (DecodeError& e) {
      e.PrependKey(k.str());
      throw;
    }
  }

  // RFC 8746 tag 86 wraps a byte string of little-endian IEEE 754 doubles: an array of
  // len / 8 numbers, read without a tree node per element on the wire.
  Value Float64LittleEndianArray() {
    const std::uint8_t ib = Byte();
    if (ib >> 5 != 2) Fail("tag 86 (a typed array of float64, little endian) must wrap a byte string");
    if ((ib & 0x1f) == 31) Fail("indefinite-length byte strings are not supported");
    const std::uint64_t len = Argument(ib & 0x1f);
    if (len > Remaining()) Fail("typed array of " + std::to_string(len) + " bytes, but only " +
                                std::to_string(Remaining()) + " remain");
    if (len % 8 != 0)
      Fail("typed array (tag 86) of " + std::to_string(len) + " bytes: not a whole number of float64s (8 bytes each)");
    const std::size_t n = len / 8;
    const auto* b = reinterpret_cast<const unsigned char*>(s_.data() + pos_);
    Value* out = doc_.Allocate<Value>(n);
    for (std::size_t i = 0; i < n; ++i, b += 8) {
      std::uint64_t bits = 0;
      for (int k = 7; k >= 0; --k) bits = bits << 8 | b[k];
      double d;
      std::memcpy(&d, &bits, 8);
      new (out + i) Value(Number(d, false));
    }
    pos_ += len;
    doc_.note_typed_array();
    Value v;
    v.kind = Kind::kArray;
    v.size = static_cast<std::uint32_t>(n);
    v.ptr = out;
    return v;
  }
  Value Map(const Member* m, std::size_t n) {
    if (const auto* dup = DuplicateKey(m, n)) Fail("duplicate key \"" + std::string(*dup) + "\"");
    Value v;
    v.kind = Kind::kObject;
    v.size = static_cast<std::uint32_t>(n);
    v.ptr = m;
    return v;
  }
  Value IndefiniteMap(int depth) {
    std::vector<Member> tmp;
    while (!AtBreak()) {
      doc_.Charge(sizeof(Member));
      tmp.push_back(MapEntry(depth));
    }
    ++pos_;
    Member* out = doc_.Allocate<Member>(tmp.size());
    for (std::size_t i = 0; i < tmp.size(); ++i) new (out + i) Member(tmp[i]);
    return Map(out, tmp.size());
  }

  Value Item(int depth, bool allow_break) {
    (void)allow_break;
    const std::uint8_t ib = Byte();
    const std::uint8_t major = ib >> 5, ai = ib & 0x1f;
    switch (major) {
      case 0: return Number(static_cast<double>(Argument(ai)), true);
      case 1: return Number(-1.0 - static_cast<double>(Argument(ai)), true);
      case 2: Fail("byte strings are not supported");
      case 3:
        if (ai == 31) Fail("indefinite-length strings are not supported");
        return Text(Argument(ai));
      case 4: {
        if (depth + 1 > max_depth_) Fail("nesting deeper than " + std::to_string(max_depth_));
        if (ai == 31) {
          std::vector<Value> tmp;
          try {
            while (!AtBreak()) {
              doc_.Charge(sizeof(Value));
              tmp.push_back(Item(depth + 1, false));
            }
          } catch (DecodeError& e) {
            e.PrependIndex(tmp.size());
            throw;
          }
          ++pos_;
          Value v;
          v.kind = Kind::kArray;
          v.size = static_cast<std::uint32_t>(tmp.size());
          Value* out = doc_.Allocate<Value>(tmp.size());
          if (!tmp.empty()) std::memcpy(static_cast<void*>(out), tmp.data(), tmp.size() * sizeof(Value));
          v.ptr = out;
          return v;
        }
        const std::uint64_t n = Argument(ai);
        CheckCount(n);
        Value v;
        v.kind = Kind::kArray;
        v.size = static_cast<std::uint32_t>(n);
        Value* out = doc_.Allocate<Value>(n);
        std::uint64_t i = 0;
        try {
          for (; i < n; ++i) new (out + i) Value(Item(depth + 1, false));
        } catch (DecodeError& e) {
          e.PrependIndex(i);
          throw;
        }
        v.ptr = out;
        return v;
      }
      case 5: {
        if (depth + 1 > max_depth_) Fail("nesting deeper than " + std::to_string(max_depth_));
        if (ai == 31) return IndefiniteMap(depth);
        // A definite map decodes straight into the arena: no heap allocation per object (one
        // per state of a batch otherwise).
        const std::uint64_t n = Argument(ai);
        if (n > Remaining() / 2) Fail("container count larger than the remaining input");  // >= 2 bytes an entry
        Member* out = doc_.Allocate<Member>(n);
        for (std::uint64_t i = 0; i < n; ++i) new (out + i) Member(MapEntry(depth));
        return Map(out, n);
      }
      case 6: {  // tag: 86 is a typed array of float64; other typed arrays are refused; the rest ignored
        const std::uint64_t tag = Argument(ai);
        if (depth + 1 > max_depth_) Fail("nesting deeper than " + std::to_string(max_depth_));
        if (tag == 86) return Float64LittleEndianArray();
        if (tag >= 64 && tag <= 87)
          Fail("typed array tag " + std::to_string(tag) +
               " is not accepted: send float64 little endian (tag 86) or an array of numbers");
        return Item(depth + 1, false);
      }
      default: {  // 7: simple values and floats
        Value v;
        switch (ai) {
          case 20: v.kind = Kind::kBool; return v;
          case 21: v.kind = Kind::kBool; v.boolean = true; return v;
          case 22: case 23: return v;  // null, undefined
          case 25: return Number(Half(static_cast<std::uint16_t>(BigEndian(2))), false);
          case 26: return Number(Float32(), false);
          case 27: return Number(Float64(), false);
          case 31: Fail("unexpected break");
          default: Fail("unsupported simple value");
        }
      }
    }
  }
};

// ------------------------------------------------------------------------ MessagePack ----
class MsgpackParser : BinaryReader {
 public:
  MsgpackParser(std::string_view s, Document& doc, int max_depth)
      : BinaryReader(s, doc, max_depth, "MessagePack") {}
  Value Run() {
    Value v = Item(0);
    if (pos_ != s_.size()) Fail("unexpected data after the MessagePack item");
    return v;
  }

 private:
  Value Array(std::uint64_t n, int depth) {
    if (depth + 1 > max_depth_) Fail("nesting deeper than " + std::to_string(max_depth_));
    CheckCount(n);
    Value v;
    v.kind = Kind::kArray;
    v.size = static_cast<std::uint32_t>(n);
    Value* out = doc_.Allocate<Value>(n);
    for (std::uint64_t i = 0; i < n; ++i) new (out + i) Value(Item(depth + 1));
    v.ptr = out;
    return v;
  }
  Value Map(std::uint64_t n, int depth) {
    if (depth + 1 > max_depth_) Fail("nesting deeper than " + std::to_string(max_depth_));
    CheckCount(n);
    Value v;
    v.kind = Kind::kObject;
    v.size = static_cast<std::uint32_t>(n);
    Member* out = doc_.Allocate<Member>(n);
    for (std::uint64_t i = 0; i < n; ++i) {
      const Value k = Item(depth + 1);
      if (!k.is_string()) Fail("map keys must be strings");
      const Value val = Item(depth + 1);
      new (out + i) Member{k.str(), val};
    }
    if (const auto* dup = DuplicateKey(out, n)) Fail("duplicate key \"" + std::string(*dup) + "\"");
    v.ptr = out;
    return v;
  }
  Value Item(int depth) {
    const std::uint8_t b = Byte();
    if (b <= 0x7f) return Number(b, true);
    if (b >= 0xe0) return Number(static_cast<std::int8_t>(b), true);
    if ((b & 0xf0) == 0x80) return Map(b & 0x0f, depth);
    if ((b & 0xf0) == 0x90) return Array(b & 0x0f, depth);
    if ((b & 0xe0) == 0xa0) return Text(b & 0x1f);
    Value v;
    switch (b) {
      case 0xc0: return v;
      case 0xc2: v.kind = Kind::kBool; return v;
      case 0xc3: v.kind = Kind::kBool; v.boolean = true; return v;
      case 0xca: return Number(Float32(), false);
      case 0xcb: return Number(Float64(), false);
      case 0xcc: return Number(static_cast<double>(BigEndian(1)), true);
      case 0xcd: return Number(static_cast<double>(BigEndian(2)), true);
      case 0xce: return Number(static_cast<double>(BigEndian(4)), true);
      case 0xcf: return Number(static_cast<double>(BigEndian(8)), true);
      case 0xd0: return Number(static_cast<std::int8_t>(BigEndian(1)), true);
      case 0xd1: return Number(static_cast<std::int16_t>(BigEndian(2)), true);
      case 0xd2: return Number(static_cast<std::int32_t>(BigEndian(4)), true);
      case 0xd3: return Number(static_cast<double>(static_cast<std::int64_t>(BigEndian(8))), true);
      case 0xd9: return Text(BigEndian(1));
      case 0xda: return Text(BigEndian(2));
      case 0xdb: return Text(BigEndian(4));
      case 0xdc: return Array(BigEndian(2), depth);
      case 0xdd: return Array(BigEndian(4), depth);
      case 0xde: return Map(BigEndian(2), depth);
      case 0xdf: return Map(BigEndian(4), depth);
      default: Fail("unsupported type byte (binary and extension types are not accepted)");
    }
  }
};

}  // namespace

Document Document::Parse(std::string_view body, Format format, int max_depth, std::size_t max_bytes) {
  Document doc;
  doc.budget_ = max_bytes;
  switch (format) {
    case Format::kJson:
      // A UTF-8 byte order mark (EF BB BF) is not JSON (RFC 8259 8.1) but some editors and
      // Windows tools write one: it is skipped. Byte offsets in errors count from after it.
      if (body.substr(0, 3) == "\xEF\xBB\xBF") body.remove_prefix(3);
      if (body.substr(0, 2) == "\xFE\xFF" || body.substr(0, 2) == "\xFF\xFE")
        throw DecodeError(0, "malformed JSON at byte 0: a UTF-16 byte order mark; JSON bodies are UTF-8");
      doc.root_ = JsonParser(body, doc, max_depth).Run();
      break;
    case Format::kCbor:
      if (body.empty()) throw DecodeError(0, "malformed CBOR: empty body");
      doc.root_ = CborParser(body, doc, max_depth).Run();
      break;
    case Format::kMsgpack:
      if (body.empty()) throw DecodeError(0, "malformed MessagePack: empty body");
      doc.root_ = MsgpackParser(body, doc, max_depth).Run();
      break;
  }
  return doc;
}

}  // namespace chaindyn::api
