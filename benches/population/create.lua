-- wrk script: every request creates a session of the computed scenario
-- SCENARIO (the session's first question is in the 201); with JOIN_KEY, as
-- a participant would, with the scenario's join key.
local body = '{"scenario": "' .. os.getenv("SCENARIO") .. '"}'
local headers = {["Content-Type"] = "application/json"}
if os.getenv("JOIN_KEY") then headers["Authorization"] = "Bearer " .. os.getenv("JOIN_KEY") end

function request()
  return wrk.format("POST", "/v1/sessions", headers, body)
end

-- Counts the responses that were not 201.
local refused = 0
function response(status, headers, body)
  if status ~= 201 then refused = refused + 1 end
end
