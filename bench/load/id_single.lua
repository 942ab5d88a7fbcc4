-- wrk: single-state POST /inverse-dynamics for the Panda (9 joints: 7 arm + 2 fingers).
-- 64 different states cycled, so nothing is answered from a cache.
wrk.method = "POST"
wrk.headers["Content-Type"] = "application/json"
local bodies = {}
math.randomseed(42)
local n = tonumber(os.getenv("DOF") or "9")
local robot = os.getenv("ROBOT") or "panda"
local function vec()
  local t = {}
  for i = 1, n do t[i] = string.format("%.17g", (math.random() - 0.5) * 2) end
  return "[" .. table.concat(t, ",") .. "]"
end
for i = 1, 64 do
  bodies[i] = '{"robot":"' .. robot .. '","q":' .. vec() .. ',"qd":' .. vec() .. ',"qdd":' .. vec() .. '}'
end
local k = 0
request = function()
  k = k % #bodies + 1
  return wrk.format(nil, "/inverse-dynamics", nil, bodies[k])
end
