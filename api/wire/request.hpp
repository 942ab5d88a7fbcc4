// chaindyn/api/wire/request.hpp — reading a request document field by field.
//
// An ObjectReader walks one JSON object: every Get() marks the field as known, and Finish()
// rejects whatever was not asked for ("unknown field", so typos are caught). Every error is
// an ApiError pointing at the field (JSON pointer, e.g. "/states/3/q").
// null counts as absent for optional fields.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "api/wire/problem.hpp"
#include "api/wire/value.hpp"
#include "core/types.hpp"

namespace chaindyn::api {

class ObjectReader {
 public:
  // Throws unless `v` is an object. `pointer` is the object's own JSON pointer ("" = root).
  ObjectReader(const Value& v, std::string pointer);

  const std::string& pointer() const { return pointer_; }
  std::string Pointer(std::string_view key) const { return pointer_ + "/" + PointerToken(key); }

  // The field, or nullptr if absent or null; marks it as known either way.
  const Value* Get(std::string_view key);
  // The field; throws "missing field" if absent.
  const Value& Require(std::string_view key);
  bool Has(std::string_view key) const;

  double Number(std::string_view key, std::optional<double> fallback = std::nullopt);
  // An integer in [lo, hi].
  std::int64_t Integer(std::string_view key, std::int64_t lo, std::int64_t hi,
                       std::optional<std::int64_t> fallback = std::nullopt);
  bool Bool(std::string_view key, bool fallback);
  std::string String(std::string_view key, std::optional<std::string> fallback = std::nullopt);

  // Throws "unknown field" for the first field no Get()/Require() asked for.
  void Finish() const;

 private:
  const Value& v_;
  std::string pointer_;
  std::uint64_t used_ = 0;
};

// A finite number.
double ReadNumber(const Value& v, const std::string& pointer);
// An array of exactly n finite numbers into out (resized). `what` names it in messages
// ("q has 5 entries, the robot has 7 joints").
void ReadVector(const Value& v, const std::string& pointer, std::string_view what, int n, VectorXd& out,
                std::string_view expected = "the robot has {n} joints");
Vector3d ReadVector3(const Value& v, const std::string& pointer, std::string_view what);
Vector6d ReadVector6(const Value& v, const std::string& pointer, std::string_view what);
// A rows x cols matrix given as nested row arrays.
void ReadMatrix(const Value& v, const std::string& pointer, int rows, int cols, MatrixXd& out);

}  // namespace chaindyn::api
