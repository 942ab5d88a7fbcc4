// chaindyn/api/wire/value.hpp — a compact read-only document tree decoded from a request body.
//
// One tree for the three wire formats the API accepts (JSON, CBOR, MessagePack), so the
// request readers do not care which one the client sent. Values are small PODs stored in a
// per-document arena: a 10,000-state batch decodes without one allocation per array.
// Numbers are doubles (integers are exact up to 2^53); `integral` says the wire form was an
// integer. Strings are views into the document (escapes already decoded).
// A CBOR typed array of float64 (RFC 8746, tag 86: little endian) decodes to an array of
// numbers like any other, and the document remembers that the client sent one.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace chaindyn::api {

enum class Kind : std::uint8_t { kNull, kBool, kNumber, kString, kArray, kObject };

const char* KindName(Kind k);  // "null", "boolean", "number", "string", "array", "object"

struct Member;

struct Value {
  Kind kind = Kind::kNull;
  bool boolean = false;
  bool integral = false;   // number written as an integer on the wire
  std::uint32_t size = 0;  // string length, array or object element count
  double number = 0;
  const void* ptr = nullptr;

  bool is_null() const { return kind == Kind::kNull; }
  bool is_number() const { return kind == Kind::kNumber; }
  bool is_string() const { return kind == Kind::kString; }
  bool is_array() const { return kind == Kind::kArray; }
  bool is_object() const { return kind == Kind::kObject; }
  std::string_view str() const { return {static_cast<const char*>(ptr), size}; }
  const Value* items() const { return static_cast<const Value*>(ptr); }
  const Value& operator[](std::size_t i) const { return items()[i]; }
  const Member* members() const { return static_cast<const Member*>(ptr); }
  // The member called `key`, or nullptr (objects only; linear scan, objects are small).
  const Value* find(std::string_view key) const;
};

struct Member {
  std::string_view key;
  Value value;
};

// Thrown by the decoders: `offset` is the byte position in the body where decoding failed,
// `pointer` the JSON pointer of the value being decoded there ("" = the document itself).
class DecodeError : public std::runtime_error {
 public:
  DecodeError(std::size_t offset, const std::string& what) : std::runtime_error(what), offset_(offset) {}
  std::size_t offset() const noexcept { return offset_; }
  const std::string& pointer() const noexcept { return pointer_; }
  // The enclosing containers add their member key or index on the way out.
  void PrependKey(std::string_view key);
  void PrependIndex(std::size_t index);

 private:
  std::size_t offset_;
  std::string pointer_;
};

// Thrown when decoding would hold more than the document's memory budget (Document::Parse).
class DecodeTooLarge : public DecodeError {
 public:
  explicit DecodeTooLarge(std::size_t budget)
      : DecodeError(0, "the decoded document needs more than " + std::to_string(budget) + " bytes of memory"),
        budget_(budget) {}
  std::size_t budget() const noexcept { return budget_; }

 private:
  std::size_t budget_;
};

enum class Format { kJson, kCbor, kMsgpack };

// Owns the arena; root() stays valid as long as the Document lives.
class Document {
 public:
  Document() = default;
  Document(Document&&) = default;
  Document& operator=(Document&&) = default;

  const Value& root() const { return root_; }

  // Decodes `body` (which the document keeps a reference to for unescaped strings: the
  // caller keeps `body` alive as long as the document). max_depth bounds nesting; max_bytes
  // the memory the decoding may hold (the arena's chunks and the decoders' scratch, counted as
  // values are built; DecodeTooLarge beyond). A count read from the wire is only bounded by the
  // bytes that remain, and nested containers each announce theirs before their elements are
  // read: without the budget 64 nested lies of n elements would reserve 64 n Values.
  static Document Parse(std::string_view body, Format format, int max_depth = 64,
                        std::size_t max_bytes = static_cast<std::size_t>(-1));

  // Arena allocation of n objects of trivially copyable T (used by the decoders).
  template <class T>
  T* Allocate(std::size_t n) {
    return static_cast<T*>(AllocateBytes(n * sizeof(T), alignof(T)));
  }
  char* CopyString(std::string_view s);
  // Counts `bytes` against the budget; throws DecodeTooLarge once it is exceeded.
  void Charge(std::size_t bytes) {
    if (bytes > budget_ - charged_) throw DecodeTooLarge(budget_);
    charged_ += bytes;
  }
  void set_root(const Value& v) { root_ = v; }
  // True once the body held a CBOR typed array (tag 86): the answer then uses them too.
  bool typed_arrays() const { return typed_arrays_; }
  void note_typed_array() { typed_arrays_ = true; }

 private:
  void* AllocateBytes(std::size_t bytes, std::size_t align);
  struct Chunk {
    std::unique_ptr<unsigned char[]> data;
    std::size_t size = 0, used = 0;
  };
  std::vector<Chunk> chunks_;
  Value root_;
  bool typed_arrays_ = false;
  std::size_t budget_ = static_cast<std::size_t>(-1), charged_ = 0;
};

}  // namespace chaindyn::api
