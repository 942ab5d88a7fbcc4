-- wrk soak mix (bench/load/soak.sh): queries, simulations and fetches of their results.
-- Per request, by weight: single-state inverse dynamics (55), 50-state batch mass matrix (5),
-- forward dynamics (10), POST /simulate of 0.5 s Panda RK4 with frames (4), a frame of a
-- recent simulation (14: first fetch renders it, later ones hit the disk cache), the
-- simulation itself (6), its plot (4), /robots/panda (2).
-- Results are only fetched while younger than MAX_AGE s (set below the server's --result-ttl),
-- so every answer must be 2xx: any other status is counted and reported by done().
math.randomseed(os.time())
local n = 9
local max_age = tonumber(os.getenv("MAX_AGE") or "45")
local function vec(scale)
  local t = {}
  for i = 1, n do t[i] = string.format("%.6f", (math.random() - 0.5) * 2 * scale) end
  return "[" .. table.concat(t, ",") .. "]"
end
local json = {["Content-Type"] = "application/json"}
local id_bodies, fd_bodies, batch_bodies = {}, {}, {}
for i = 1, 32 do
  id_bodies[i] = '{"robot":"panda","q":' .. vec(1) .. ',"qd":' .. vec(1) .. ',"qdd":' .. vec(1) .. '}'
  fd_bodies[i] = '{"robot":"panda","q":' .. vec(1) .. ',"qd":' .. vec(1) .. ',"tau":' .. vec(5) .. '}'
end
for i = 1, 4 do
  local s = {}
  for k = 1, 50 do s[k] = '{"q":' .. vec(1) .. '}' end
  batch_bodies[i] = '{"robot":"panda","states":[' .. table.concat(s, ",") .. ']}'
end
-- q0 inside the Panda's joint limits (the default "joint_limits": "enforce" refuses others)
local sim_body = '{"robot":"panda","q0":[0,-0.5,0,-2,0,1.6,0.8,0.02,0.02],"qd0":' .. vec(0.2) .. ',"dt":0.001,"duration":0.5,' ..
                 '"integrator":"rk4","record_every":10,"render":{"fps":10,"width":320,"height":240}}'
local kinds = {{"id", 55}, {"mm", 5}, {"fd", 10}, {"sim", 4}, {"frame", 14}, {"get", 6}, {"plot", 4}, {"robot", 2}}
local total = 0
for _, k in ipairs(kinds) do total = total + k[2] end

-- per thread (each wrk thread has its own Lua state)
sims = {}        -- {id, time} of recent simulations, newest last
ok, bad, bad5, nsim, nframe = 0, 0, 0, 0, 0
first_bad = ""

local function pick()
  local r = math.random() * total
  for _, k in ipairs(kinds) do
    r = r - k[2]
    if r <= 0 then return k[1] end
  end
  return "id"
end

local function recent()
  local now = os.time()
  while #sims > 0 and now - sims[1][2] > max_age do table.remove(sims, 1) end
  if #sims == 0 then return nil end
  return sims[math.random(#sims)][1]
end

request = function()
  local kind = pick()
  local id = nil
  if kind == "frame" or kind == "get" or kind == "plot" then
    id = recent()
    if not id then kind = "sim" end
  end
  if kind == "id" then return wrk.format("POST", "/inverse-dynamics", json, id_bodies[math.random(#id_bodies)]) end
  if kind == "mm" then return wrk.format("POST", "/mass-matrix", json, batch_bodies[math.random(#batch_bodies)]) end
  if kind == "fd" then return wrk.format("POST", "/forward-dynamics", json, fd_bodies[math.random(#fd_bodies)]) end
  if kind == "sim" then return wrk.format("POST", "/simulate", json, sim_body) end
  if kind == "frame" then return wrk.format("GET", "/simulations/" .. id .. "/frames/" .. math.random(0, 4) .. ".png") end
  if kind == "get" then return wrk.format("GET", "/simulations/" .. id) end
  if kind == "plot" then return wrk.format("GET", "/simulations/" .. id .. "/plot.svg") end
  return wrk.format("GET", "/robots/panda")
end

response = function(status, headers, body)
  if status >= 200 and status < 300 then
    ok = ok + 1
    local loc = headers["Location"]  -- only POST /simulate answers carry one
    local id = loc and string.match(loc, "^/simulations/(%x+)$")
    if id then
      nsim = nsim + 1
      sims[#sims + 1] = {id, os.time()}
      if #sims > 64 then table.remove(sims, 1) end
    elseif headers["Content-Type"] == "image/png" then
      nframe = nframe + 1
    end
  else
    bad = bad + 1
    if status >= 500 then bad5 = bad5 + 1 end
    if first_bad == "" then first_bad = status .. " " .. string.sub(body, 1, 300) end
  end
end

local threads = {}
setup = function(thread) threads[#threads + 1] = thread end

done = function(summary, latency, requests)
  local o, b, b5, s, f = 0, 0, 0, 0, 0
  local fb = ""
  for _, t in ipairs(threads) do
    o = o + t:get("ok"); b = b + t:get("bad"); b5 = b5 + t:get("bad5")
    s = s + t:get("nsim"); f = f + t:get("nframe")
    if fb == "" then fb = t:get("first_bad") end
  end
  io.write(string.format("SOAK answers: %d 2xx, %d non-2xx (%d 5xx); %d simulations, %d frames\n", o, b, b5, s, f))
  io.write(string.format("SOAK latency: p50 %.2f ms, p90 %.2f ms, p99 %.2f ms, max %.2f ms\n",
    latency:percentile(50) / 1000, latency:percentile(90) / 1000, latency:percentile(99) / 1000, latency.max / 1000))
  if fb ~= "" then io.write("SOAK first non-2xx: " .. fb .. "\n") end
end
