// chaindyn/api/wire/problem.hpp — errors as RFC 9457 problem documents.
//
// Every error the API answers is an ApiError turned into application/problem+json:
//   {"type": "urn:chaindyn:problem:invalid-request", "title": "invalid request", "status": 400,
//    "detail": "q has 5 entries, the robot has 7 joints", "pointer": "/q"}
// `pointer` is a JSON pointer (RFC 6901) to the failing field of the request body; batch
// entries carry their index ("/states/3/q").
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>

namespace chaindyn::api {

class ApiError : public std::runtime_error {
 public:
  ApiError(int status, std::string type, std::string title, const std::string& detail, std::string pointer = {})
      : std::runtime_error(detail), status_(status), type_(std::move(type)), title_(std::move(title)),
        pointer_(std::move(pointer)), detail_(detail) {}

  int status() const noexcept { return status_; }
  const std::string& type() const noexcept { return type_; }      // last part of the type URN
  const std::string& title() const noexcept { return title_; }
  const std::string& pointer() const noexcept { return pointer_; }
  // The whole detail: what() is a C string and would stop at a NUL echoed from the request
  // ("no robot called \"ur5\0.urdf\"").
  const std::string& detail() const noexcept { return detail_; }
  // Name and value of the limit that was exceeded (empty otherwise).
  std::string limit_name;
  double limit_value = 0;
  // > 0: sent as a Retry-After header (seconds), e.g. a full result store (507).
  long long retry_after_s = 0;
  // A client over its share (429/507): its own numbers, sent as the problem's "client",
  // "used", "asked" and "cap" members (client empty: none sent).
  struct Share {
    std::string client;
    std::uint64_t used = 0, asked = 0, cap = 0;
  } share;

 private:
  int status_;
  std::string type_, title_, pointer_, detail_;
};

// 400 "invalid request" at `pointer`.
inline ApiError Invalid(const std::string& pointer, const std::string& detail) {
  return ApiError(400, "invalid-request", "invalid request", detail, pointer);
}
// 400 "limit exceeded": a configured limit (named as its flag, e.g. "max-steps-dof").
inline ApiError LimitExceeded(const std::string& pointer, const std::string& detail, const std::string& limit,
                              double value) {
  ApiError e(400, "limit-exceeded", "limit exceeded", detail, pointer);
  e.limit_name = limit;
  e.limit_value = value;
  return e;
}
// The compute deadline of the request this thread is answering, for work that is not given
// its Call (the robot registry's mesh conversions): throws 503 "timeout" once it has passed.
// Outside a request (start-up, a simulation job's thread) there is none.
void CheckThreadDeadline();

// 422 "too-many-triangles": a picture of `triangles` triangles, over --max-triangles `cap`.
inline ApiError TooManyTriangles(std::size_t triangles, std::size_t cap) {
  ApiError e(422, "too-many-triangles", "too many triangles",
             "the picture has " + std::to_string(triangles) + " triangles (its meshes and shapes), more than " +
                 "--max-triangles " + std::to_string(cap),
             "/robot");
  e.limit_name = "max-triangles";
  e.limit_value = static_cast<double>(cap);
  return e;
}
// 413 "response too large": an answer estimated at `estimate` bytes before it is computed,
// over --max-response-bytes `cap`.
inline ApiError ResponseTooLarge(const std::string& pointer, const std::string& detail, std::uint64_t estimate,
                                 std::uint64_t cap) {
  ApiError e(413, "response-too-large", "response too large",
             detail + ": about " + std::to_string(estimate) + " bytes, more than --max-response-bytes " +
                 std::to_string(cap),
             pointer);
  e.limit_name = "max-response-bytes";
  e.limit_value = static_cast<double>(cap);
  return e;
}
// A write to the data dir that failed with `error` (errno): 507 "storage" for a full disk or
// quota (ENOSPC, EDQUOT), 503 "storage" otherwise. `what` is "the upload", "the result", ...;
// the detail names the errno text, never the server's paths.
ApiError StorageError(int error, const std::string& what);

inline ApiError NotFound(const std::string& detail, const std::string& pointer = {}) {
  return ApiError(404, "not-found", "not found", detail, pointer);
}

// Escapes one reference token of a JSON pointer: "~" -> "~0", "/" -> "~1".
std::string PointerToken(std::string_view key);

// The problem document as JSON text.
std::string ProblemJson(const ApiError& e, std::string_view instance = {});

}  // namespace chaindyn::api
