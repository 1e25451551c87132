-- wrk script: every request creates a session of the computed scenario
-- SCENARIO (the session's first question is in the 201).
local body = '{"scenario": "' .. os.getenv("SCENARIO") .. '"}'

function request()
  return wrk.format("POST", "/v1/sessions", {["Content-Type"] = "application/json"}, body)
end

-- Counts the responses that were not 201.
local refused = 0
function response(status, headers, body)
  if status ~= 201 then refused = refused + 1 end
end
