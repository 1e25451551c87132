#!/usr/bin/env bash
# The README's curl walk-through ("A session with curl"), command for
# command: everything after these first lines is the README's walk-through
# blocks, and tests/process.rs checks that the two agree and runs them
# against the real binary. Start the service first (`cargo run --release`,
# listening on localhost:8080), then run `examples/walkthrough.sh`; for a
# service elsewhere, give its address: `IMPLICIT_GOALS_ADDR=127.0.0.1:9000
# examples/walkthrough.sh` (the variable `serve` itself reads).
set -euo pipefail
cd "$(dirname "$0")/.."

# Every curl below names localhost:8080, as the README does; this one sends
# it to the address given instead.
address=${IMPLICIT_GOALS_ADDR:-localhost:8080}
curl() { command curl "${@//localhost:8080/$address}"; }

body=$(printf '{"robot": %s, "humans": %s}' "$(cat examples/museum/robot.json)" "$(cat examples/museum/humans.json)")

# 1. Create a session: 202 with a Location header; the computation runs in the background.
#    With an Idempotency-Key, a retry of the same request gets the same session
#    ($$, this shell's process id, keeps this walk-through's key apart from the next one's).
created=$(curl -s -X POST localhost:8080/v1/sessions -H 'content-type: application/json' \
               -H "Idempotency-Key: museum-$$" -d "$body")
echo "$created"
#   {"id":"5ded…","status":"queued",…}
id=$(echo "$created" | sed -E 's/^\{"id":"([^"]+)".*/\1/')

# 2. The next question: ?wait=25 holds the request until the computation ends
#    (at most 25 s; a 202 means it is still computing, ask again).
curl -s "localhost:8080/v1/sessions/$id/query?wait=25"; echo
#   {"state":"centre","label":"the city centre","bottleneck_in":[1],
#    "expected_remaining_cost":1.5,"asked_so_far":0,
#    "question":"Do you want the route to pass through the city centre?",
#    "explanation":"In 1 of the 2 ways you might see the task, every route to the goal passes the city centre."}

# 3. Answer it (any unanswered candidate may be answered, in any order).
curl -s -X POST "localhost:8080/v1/sessions/$id/answers" \
     -H 'content-type: application/json' -d '{"state": "centre", "is_subgoal": false}'; echo
#   the session, now "finished": {"id":"5ded…","status":"finished",…,"outcome":{"kind":"achievable",…},…}

# 4. When /query answers 409 (no question left), fetch the policy.
curl -s "localhost:8080/v1/sessions/$id/policy"; echo
#   {"kind":"achievable","subgoals":["street","bridge","square"],"value":0.8145062499999999,
#    "value_exact":true,"reach_probability":1.0,"expected_steps":4.0,
#    "route":[{"state":"hotel","label":"your hotel"},{"state":"street","label":"the main street"},
#             {"state":"bridge","label":"the river bridge"},{"state":"square","label":"the museum square"},
#             {"state":"museum","label":"the museum"}],
#    "left_out":[],"honour_probability":1.0,
#    "policy":{"order":null,"rules":[{"state":"hotel","visited":[],"action":"walk"},…]}}

curl -sN "localhost:8080/v1/sessions/$id/events"
#   event: outcome
#   id: 1
#   data: {"kind":"achievable","subgoals":["street","bridge","square"],…}

# 5. A scenario: one task for many people, computed once (learning a prior from their answers).
scenario=$(curl -s -X POST localhost:8080/v1/scenarios -H 'content-type: application/json' \
                -d "${body%\}}, \"name\": \"to the museum\", \"learn\": true}")
sid=$(echo "$scenario" | sed -E 's/^\{"id":"([^"]+)".*/\1/')
curl -s "localhost:8080/v1/scenarios/$sid?wait=25" >/dev/null

# 6. A person's session of it: 201, already asking (no computation of its own).
person=$(curl -s -X POST localhost:8080/v1/sessions -H 'content-type: application/json' \
              -d "{\"scenario\": \"$sid\"}")
echo "$person"
#   {"id":"8c1f…","status":"awaiting_answer",…,"next_query":{"state":"centre",…},…,
#    "scenario":"…","prior_version":0}
pid=$(echo "$person" | sed -E 's/^\{"id":"([^"]+)".*/\1/')
curl -s -X POST "localhost:8080/v1/sessions/$pid/answers" -H 'content-type: application/json' \
     -d '{"state": "centre", "is_subgoal": false}' >/dev/null

# 7. The study data: each finished session with its answers, timed (CSV with -H 'accept: text/csv').
curl -s "localhost:8080/v1/scenarios/$sid/sessions"
#   {"id":"8c1f…","created_at":"…","finished_at":"…","prior_version":0,
#    "answers":[{"state":"centre","is_subgoal":false,"answered_at":"…","asked":true}],
#    "questions":1,"outcome_kind":"achievable","subgoals":["street","bridge","square"]}
