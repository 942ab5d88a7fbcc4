// chaindyn/api/endpoints/openapi.hpp — building blocks for the OpenAPI fragments of the routes.
//
// Each route (api/endpoints/*.cpp) describes its own request and response with these; the
// document itself is assembled by OpenApiJson() (api/route.hpp) from Routes() and the
// families' component schemas.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace chaindyn::api::openapi {

using nlohmann::json;

// {"$ref": "#/components/schemas/<name>"}
json Ref(const std::string& name);
// An array of numbers, any length / exactly 6 entries / rows of numbers.
json Vec(const std::string& what);
json Vec6(const std::string& what);
json Rows(const std::string& what);
// A closed object (additionalProperties false) with `props`, `required` listed if any.
json Obj(json props, std::vector<std::string> required = {});
// A query body: the single-state fields at the top level, or a batch under "states".
json QueryBody(json common, json state, std::vector<std::string> required_state);
// A query answer: `result`, or {"results": [result, ...]} for a batch.
json QueryAnswer(json result);
// A content map: JSON, and CBOR and MessagePack unless binary_formats is false.
json Content(const json& schema, bool binary_formats = true);
// A response whose body is a problem document of one of `types` (the last part of the type
// URN: "invalid-request"), listed as "x-problem-types" and enforced by the schema; with
// retry_after the Retry-After header is declared.
json ProblemResponse(const std::string& description, const std::vector<std::string>& types,
                     bool retry_after = false);
// {"required": true, "content": Content(schema)}
json JsonRequestBody(const json& schema);
// {"description": "OK", "content": Content(schema)}
json JsonOk(const json& schema);
// A 200 response of one media type without a schema ("PNG image", "image/png").
json MediaOk(const std::string& description, const std::string& media_type);

// Fields several families share.
json RobotField();                        // "robot": a name or {"urdf": ...}
json LoadFields();                        // robot, gravity, f_tip, tip_frame
json JointVector(const std::string& what);  // n entries, e.g. "joint positions (rad | m)"
json FrameField();                        // "frame": a frame name, default the tip

}  // namespace chaindyn::api::openapi
