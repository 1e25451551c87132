#!/usr/bin/env bash
# The README's curl walk-through: create a session from examples/museum,
# wait for each question (?wait=25 holds the request while it computes),
# answer every question as a tourist who wants to cross the river bridge,
# then fetch the policy.
set -euo pipefail
base=${BASE_URL:-http://127.0.0.1:8080}
cd "$(dirname "$0")/museum"

reply=$(mktemp)
trap 'rm -f "$reply"' EXIT

body=$(printf '{"robot": %s, "humans": %s}' "$(cat robot.json)" "$(cat humans.json)")
id=$(curl -sf -X POST "$base/v1/sessions" -H 'content-type: application/json' \
          -H 'Idempotency-Key: walkthrough-'"$$" -d "$body" \
     | sed -E 's/^\{"id":"([^"]+)".*/\1/')
echo "session $id"

while :; do
  code=$(curl -s -o "$reply" -w '%{http_code}' "$base/v1/sessions/$id/query?wait=25")
  case $code in
    202) ;;                                             # still computing after 25 s: ask again
    200) state=$(sed -E 's/^\{"state":"([^"]+)".*/\1/' "$reply")
         answer=$([ "$state" = bridge ] && echo true || echo false)
         echo "asked about $state, answering $answer"
         curl -sf -X POST "$base/v1/sessions/$id/answers" -H 'content-type: application/json' \
              -d "{\"state\": \"$state\", \"is_subgoal\": $answer}" > /dev/null ;;
    409) break ;;                                       # finished: no question left
    *)   cat "$reply"; exit 1 ;;
  esac
done
curl -sf "$base/v1/sessions/$id/policy"
echo
