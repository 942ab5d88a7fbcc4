// chaindyn/api/wire/query.hpp — what every dynamics query shares: the robot, the loads (gravity,
// f_tip, tip_frame) and the single-state / batch ("states": [...]) shape.
#pragma once

#include <string>
#include <utility>

#include "api/wire/request.hpp"
#include "api/http/service.hpp"
#include "core/loads.hpp"

namespace chaindyn::api {

struct Query {
  RobotPtr robot;
  const Model* model = nullptr;
  Loads loads;
};

// Reads "robot" (required), and when with_loads: "gravity", "f_tip", "tip_frame" (optional;
// gravity defaults to the robot's).
Query ReadQuery(Call& call, ObjectReader& top, bool with_loads);

// Maps a core InvalidArgument's argument name to the request field under `prefix`.
std::string ArgumentPointer(const std::string& prefix, const std::string& argument);

// The "states" array of a batch query, checked: an array of at most limits().max_batch
// entries, and none of the single-state fields at the top level. Finishes `top` (its other
// members are read by now). Throws ApiError naming the field.
const Value& BatchStates(Call& call, ObjectReader& top);

// Runs `state(reader, pointer_prefix, writer)` once on the top-level object (single state,
// answer written as an object at the root) or once per entry of "states" (answer
// {"results": [...]} in the same order). `state` reads its fields, calls reader.Finish(),
// computes and writes one result object. Core InvalidArguments are mapped to the entry.
// The answer's size is estimated from the first state's (every state has the same shape):
// over --max-response-bytes it is refused (413) before the other states are computed.
template <class StateFn>
void RunStates(Call& call, ObjectReader& top, StateFn&& state, std::size_t reserve_per_state = 256) {
  if (!top.Has("states")) {
    Writer w = call.MakeWriter(reserve_per_state);
    try {
      state(top, std::string(), w);
    } catch (const chaindyn::InvalidArgument& e) {
      throw Invalid(ArgumentPointer("", e.argument()), e.what());
    }
    call.Reply(w);
    return;
  }
  const Value& states = BatchStates(call, top);
  Writer w = call.MakeWriter(64 + reserve_per_state * states.size);
  w.BeginObject(1);
  w.Key("results");
  w.BeginArray(states.size);
  for (std::uint32_t i = 0; i < states.size; ++i) {
    const std::string prefix = "/states/" + std::to_string(i);
    ObjectReader s(states[i], prefix);
    try {
      state(s, prefix, w);
    } catch (const chaindyn::InvalidArgument& e) {
      throw Invalid(ArgumentPointer(prefix, e.argument()), e.what());
    }
    if (i == 0)
      call.CheckResponseSize(0, "/states", "the answer of " + std::to_string(states.size) + " states",
                             static_cast<double>(w.buffer().size()) * states.size);
    call.CheckDeadline();  // ~25 ns: every state (one of a long chain may take milliseconds)
  }
  w.End();
  w.End();
  call.service.metrics().batch_states.fetch_add(states.size, std::memory_order_relaxed);
  call.Reply(w);
}

}  // namespace chaindyn::api
