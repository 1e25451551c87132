-- wrk script: every request is a new answer ("no") to one of SESSIONS
-- prepared sessions, round-robin over the sessions so that no session has
-- two answers in flight; each wrk thread takes its own share of them. A
-- line of SESSIONS is a session id, or an id and the session's key, which
-- the answer then carries as a participant's page would.
local ids = {}
local keys = {}
for line in io.lines(os.getenv("SESSIONS")) do
  local id, key = line:match("^(%S+)%s+(%S+)$")
  if id then
    ids[#ids + 1] = id
    keys[id] = key
  else
    ids[#ids + 1] = line
  end
end
local candidates = tonumber(os.getenv("CANDIDATES"))
local threads = tonumber(os.getenv("THREADS"))
local counter = 0

function setup(thread)
  thread:set("offset", counter)
  counter = counter + 1
end

function init(args)
  mine = {}
  for i = offset + 1, #ids, threads do mine[#mine + 1] = ids[i] end
  sent = 0
end

function request()
  local session = mine[(sent % #mine) + 1]
  local candidate = math.floor(sent / #mine) % candidates
  sent = sent + 1
  local headers = {["Content-Type"] = "application/json"}
  if keys[session] then headers["Authorization"] = "Bearer " .. keys[session] end
  return wrk.format("POST", "/v1/sessions/" .. session .. "/answers", headers,
    '{"state": "c' .. candidate .. '", "is_subgoal": false}')
end
