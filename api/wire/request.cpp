// chaindyn/api/wire/request.cpp
#include "api/wire/request.hpp"

#include <cmath>

namespace chaindyn::api {

std::string PointerToken(std::string_view key) {
  std::string out;
  out.reserve(key.size());
  for (char c : key) {
    if (c == '~') out += "~0";
    else if (c == '/') out += "~1";
    else out += c;
  }
  return out;
}

namespace {
std::string Where(const std::string& pointer) { return pointer.empty() ? "the request body" : pointer; }
}  // namespace

ObjectReader::ObjectReader(const Value& v, std::string pointer) : v_(v), pointer_(std::move(pointer)) {
  if (!v.is_object())
    throw Invalid(pointer_, Where(pointer_) + " must be an object, not " + (v.kind == Kind::kArray ? "an " : "a ") +
                                KindName(v.kind));
  if (v.size > 64) {
    // No request object has this many fields: name the first one as unknown in Finish terms.
    throw Invalid(pointer_ + "/" + PointerToken(v.members()[64].key),
                  "unknown field \"" + std::string(v.members()[64].key) + "\"");
  }
}

const Value* ObjectReader::Get(std::string_view key) {
  const Member* m = v_.members();
  for (std::uint32_t i = 0; i < v_.size; ++i) {
    if (m[i].key == key) {
      used_ |= std::uint64_t{1} << i;
      return m[i].value.is_null() ? nullptr : &m[i].value;
    }
  }
  return nullptr;
}

bool ObjectReader::Has(std::string_view key) const {
  const Value* f = v_.find(key);
  return f && !f->is_null();
}

const Value& ObjectReader::Require(std::string_view key) {
  const Value* f = Get(key);
  if (!f) throw Invalid(Pointer(key), "missing field \"" + std::string(key) + "\"");
  return *f;
}

double ObjectReader::Number(std::string_view key, std::optional<double> fallback) {
  const Value* f = Get(key);
  if (!f) {
    if (fallback) return *fallback;
    throw Invalid(Pointer(key), "missing field \"" + std::string(key) + "\"");
  }
  return ReadNumber(*f, Pointer(key));
}

std::int64_t ObjectReader::Integer(std::string_view key, std::int64_t lo, std::int64_t hi,
                                   std::optional<std::int64_t> fallback) {
  const Value* f = Get(key);
  if (!f) {
    if (fallback) return *fallback;
    throw Invalid(Pointer(key), "missing field \"" + std::string(key) + "\"");
  }
  const double d = ReadNumber(*f, Pointer(key));
  if (d != std::floor(d)) throw Invalid(Pointer(key), std::string(key) + " must be an integer");
  if (d < static_cast<double>(lo) || d > static_cast<double>(hi))
    throw Invalid(Pointer(key), std::string(key) + " must be between " + std::to_string(lo) + " and " +
                                    std::to_string(hi));
  return static_cast<std::int64_t>(d);
}

bool ObjectReader::Bool(std::string_view key, bool fallback) {
  const Value* f = Get(key);
  if (!f) return fallback;
  if (f->kind != Kind::kBool)
    throw Invalid(Pointer(key), std::string(key) + " must be a boolean, not " + KindName(f->kind));
  return f->boolean;
}

std::string ObjectReader::String(std::string_view key, std::optional<std::string> fallback) {
  const Value* f = Get(key);
  if (!f) {
    if (fallback) return *fallback;
    throw Invalid(Pointer(key), "missing field \"" + std::string(key) + "\"");
  }
  if (!f->is_string()) throw Invalid(Pointer(key), std::string(key) + " must be a string, not " + KindName(f->kind));
  return std::string(f->str());
}

void ObjectReader::Finish() const {
  const Member* m = v_.members();
  for (std::uint32_t i = 0; i < v_.size; ++i)
    if (!(used_ & (std::uint64_t{1} << i)))
      throw Invalid(Pointer(m[i].key), "unknown field \"" + std::string(m[i].key) + "\"");
}

double ReadNumber(const Value& v, const std::string& pointer) {
  if (!v.is_number()) throw Invalid(pointer, Where(pointer) + " must be a number, not " + KindName(v.kind));
  if (!std::isfinite(v.number)) throw Invalid(pointer, Where(pointer) + " must be finite");
  return v.number;
}

void ReadVector(const Value& v, const std::string& pointer, std::string_view what, int n, VectorXd& out,
                std::string_view expected) {
  if (!v.is_array())
    throw Invalid(pointer, std::string(what) + " must be an array of " + std::to_string(n) + " numbers, not " +
                               (v.is_object() ? "an " : "a ") + KindName(v.kind));
  if (static_cast<int>(v.size) != n) {
    std::string exp(expected);
    const auto at = exp.find("{n}");
    if (at != std::string::npos) exp.replace(at, 3, std::to_string(n));
    throw Invalid(pointer, std::string(what) + " has " + std::to_string(v.size) + " entries, " + exp);
  }
  out.resize(n);
  const Value* it = v.items();
  for (int i = 0; i < n; ++i) {
    if (!it[i].is_number() || !std::isfinite(it[i].number))
      out[i] = ReadNumber(it[i], pointer + "/" + std::to_string(i));
    else
      out[i] = it[i].number;
  }
}

Vector3d ReadVector3(const Value& v, const std::string& pointer, std::string_view what) {
  VectorXd x;
  ReadVector(v, pointer, what, 3, x, "expected 3");
  return x;
}

Vector6d ReadVector6(const Value& v, const std::string& pointer, std::string_view what) {
  VectorXd x;
  ReadVector(v, pointer, what, 6, x, "expected 6 (moment, then force)");
  return x;
}

void ReadMatrix(const Value& v, const std::string& pointer, int rows, int cols, MatrixXd& out) {
  if (!v.is_array() || static_cast<int>(v.size) != rows)
    throw Invalid(pointer, Where(pointer) + " must be an array of " + std::to_string(rows) + " rows");
  out.resize(rows, cols);
  VectorXd row;
  for (int r = 0; r < rows; ++r) {
    ReadVector(v[r], pointer + "/" + std::to_string(r), "row " + std::to_string(r), cols, row,
               "expected {n}");
    out.row(r) = row.transpose();
  }
}

}  // namespace chaindyn::api
