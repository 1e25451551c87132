"""Drives implicit-goals' MCP server with the official Python SDK (`mcp`,
pinned in tests/mcp/requirements.txt) over both transports: standard input
and output (`implicit-goals mcp`) and streamable HTTP (`/mcp` of `serve`).

Each transport runs whole museum sessions (list tools, create, questions,
answers, policy), checked against `implicit-goals solve` on the same models
and truths (the CLI's code path), plus an error case per tool whose text
must equal the `detail` the HTTP API gives for the same mistake.

Usage: python tests/mcp/session.py path/to/implicit-goals
"""

import asyncio
import json
import os
import socket
import subprocess
import sys
import tempfile
import urllib.error
import urllib.request

from mcp import Client, StdioServerParameters
from mcp.client.stdio import get_default_environment
from mcp.client.streamable_http import streamable_http_client
from mcp.shared._httpx_utils import create_mcp_http_client

BINARY = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else "target/debug/implicit-goals")
EXAMPLES = os.path.join(os.path.dirname(__file__), "..", "..", "examples")
TOOLS = {"create_session", "next_question", "answer", "change_answer", "get_session", "get_policy"}
TOKEN = "mcp-test-token"


def museum():
    with open(os.path.join(EXAMPLES, "museum", "robot.json")) as f:
        robot = json.load(f)
    with open(os.path.join(EXAMPLES, "museum", "humans.json")) as f:
        humans = json.load(f)
    return robot, humans


def solve(subgoals, options=None):
    """The queries and the outcome of `implicit-goals solve` for a truth set."""
    extra = []
    if options is not None:
        handle, path = tempfile.mkstemp(suffix=".json")
        with os.fdopen(handle, "w") as f:
            json.dump(options, f)
        extra = ["--options", path]
    out = subprocess.run(
        [BINARY, "solve", os.path.join(EXAMPLES, "museum", "robot.json"),
         os.path.join(EXAMPLES, "museum", "humans.json"), "--subgoals", ",".join(subgoals) or ","]
        + extra,
        check=True, capture_output=True, text=True,
    ).stdout
    body = json.loads(out)
    return body["queries"], body["outcome"]


def check(condition, message):
    if not condition:
        raise AssertionError(message)


def text_of(result):
    check(len(result.content) == 1 and result.content[0].type == "text", f"one text block: {result}")
    return result.content[0].text


async def ok(client, tool, arguments):
    result = await client.call_tool(tool, arguments)
    check(not result.is_error, f"{tool} {arguments}: {text_of(result)}")
    # The text is the same JSON as the structured content.
    check(json.loads(text_of(result)) == result.structured_content, f"{tool}: text and structure differ")
    return result.structured_content


async def error(client, tool, arguments):
    result = await client.call_tool(tool, arguments)
    check(result.is_error, f"{tool} {arguments} should fail: {result}")
    return text_of(result)


async def list_and_check_tools(client):
    listed = (await client.list_tools()).tools
    check({t.name for t in listed} == TOOLS, f"tools: {[t.name for t in listed]}")
    for tool in listed:
        check(len(tool.description) > 200, f"{tool.name} has a real description")
        check(tool.input_schema["type"] == "object", f"{tool.name} takes an object")
        check(tool.output_schema["type"] == "object", f"{tool.name} gives an object")
    create = next(t for t in listed if t.name == "create_session")
    check("Model" in create.input_schema["$defs"], "create_session's models are described")


async def whole_session(client, subgoals, options=None):
    """Runs one museum session as a user whose true subgoals are `subgoals`."""
    robot, humans = museum()
    arguments = {"robot": robot, "humans": humans}
    if options is not None:
        arguments["options"] = options
    created = await ok(client, "create_session", arguments)
    session_id = created["id"]
    check(created["status"] in ("queued", "computing", "awaiting_answer", "finished"), created["status"])
    asked, explained = [], []
    while True:
        step = await ok(client, "next_question", {"session_id": session_id, "wait": 25})
        if "question" in step:
            check(step["question"].startswith("Do you want the route to pass through "), step["question"])
            asked.append(step["state"])
            explained.append(step["explanation"])
            body = await ok(client, "answer", {
                "session_id": session_id, "state": step["state"],
                "is_subgoal": step["state"] in subgoals,
            })
            check(body["answers"][-1] == {"state": step["state"], "is_subgoal": step["state"] in subgoals},
                  "the answer is recorded")
        elif step["status"] in ("queued", "computing"):
            continue
        else:
            check(step["status"] == "finished", f"finished: {step}")
            break
    outcome = await ok(client, "get_policy", {"session_id": session_id})
    session = await ok(client, "get_session", {"session_id": session_id})
    check(session["outcome"] == outcome, "get_session shows the outcome")
    queries, expected = solve(subgoals, options)
    check(asked == queries, f"asked {asked}, solve asks {queries}")
    if options is not None and "question_price" in options and not subgoals:
        # Both crossings ruled out, the street and the square are asked for
        # their price, each saying what a "no" saves.
        check(asked[2:] == ["street", "square"], f"asked {asked}")
        for explanation in explained[2:]:
            check("If you say no, the route can be " in explanation, explanation)
    check(outcome == expected, f"outcome {outcome} differs from solve's {expected}")
    plan = outcome if outcome["kind"] == "achievable" else outcome["best_effort"]
    if plan is not None:
        # What an assistant tells the user: the route from the hotel to the
        # museum through every subgoal, its chance and its length.
        route = [stop["state"] for stop in plan["route"]]
        check(route[0] == "hotel" and route[-1] == "museum", f"route {route}")
        check(all(s in route for s in plan["subgoals"]), f"route {route} misses a subgoal")
        check(0 < plan["reach_probability"] <= 1, plan["reach_probability"])
        check(plan["expected_steps"] >= len(route) - 1, plan["expected_steps"])
    return session_id


def http(method, url, body=None, token=None):
    """An HTTP call to the API: (status, JSON body)."""
    headers = {"content-type": "application/json"}
    if token:
        headers["authorization"] = f"Bearer {token}"
    data = None if body is None else json.dumps(body).encode()
    request = urllib.request.Request(url, data=data, method=method, headers=headers)
    try:
        with urllib.request.urlopen(request) as response:
            return response.status, json.loads(response.read() or b"null")
    except urllib.error.HTTPError as e:
        return e.code, json.loads(e.read() or b"null")


async def errors(client, base=None):
    """A mistake per tool; with `base`, each text equals the HTTP problem's detail."""
    robot, humans = museum()
    bad = json.loads(json.dumps(humans))
    bad[0]["transitions"][0]["outcomes"] = {bad[0]["transitions"][0]["from"]: 0.5}
    text = await error(client, "create_session", {"robot": robot, "humans": bad})
    check(text.startswith("/humans/0/transitions/0/outcomes: "), text)
    if base:
        status, problem = http("POST", f"{base}/v1/sessions", {"robot": robot, "humans": bad}, TOKEN)
        check(status == 422 and problem["detail"] == text, f"{problem} vs {text}")
    check((await error(client, "create_session", {"example": "zoo"})).startswith("/example: "), "example")

    missing = "00000000-0000-0000-0000-000000000000"
    text = await error(client, "next_question", {"session_id": missing})
    check(text == f'no session "{missing}"', text)
    if base:
        status, problem = http("GET", f"{base}/v1/sessions/{missing}/query", token=TOKEN)
        check(status == 404 and problem["detail"] == text, f"{problem} vs {text}")
    text = await error(client, "next_question", {"session_id": missing, "wait": 26})
    check(text.startswith("/wait: "), text)

    created = await ok(client, "create_session", {"example": "museum"})
    session_id = created["id"]
    step = await ok(client, "next_question", {"session_id": session_id, "wait": 25})
    check("question" in step, f"a question: {step}")
    text = await error(client, "answer", {"session_id": session_id, "state": "nowhere", "is_subgoal": True})
    check(text == '/state: "nowhere" is not a candidate of this session', text)
    text = await error(client, "get_session", {"session_id": "not an id!"})
    check(text.startswith("a session id has 1 to 64 characters"), text)
    text = await error(client, "get_policy", {"session_id": session_id})
    check(text == "questions remain: answer the next query first", text)
    text = await error(client, "get_session", {"session_id": session_id, "extra": 1})
    check("extra" in text, text)
    return session_id, step


async def over_stdio(database):
    params = StdioServerParameters(command=BINARY, args=["mcp", "--database", database],
                                   env={**get_default_environment(), "RUST_LOG": "warn"})
    async with Client(params) as client:
        await list_and_check_tools(client)
        await whole_session(client, {"bridge"})
        await whole_session(client, set())
        await whole_session(client, set(), {"question_price": 0.001})
        await errors(client)
    print("stdio: whole sessions and errors: ok")


def raw_stdio_lines(database):
    """Every line the stdio server writes to standard output is JSON-RPC."""
    messages = [
        {"jsonrpc": "2.0", "id": 1, "method": "initialize", "params": {
            "protocolVersion": "2025-06-18", "capabilities": {},
            "clientInfo": {"name": "raw", "version": "0"}}},
        {"jsonrpc": "2.0", "method": "notifications/initialized"},
        {"jsonrpc": "2.0", "id": 2, "method": "tools/call", "params": {
            "name": "get_session", "arguments": {"session_id": "missing"}}},
        {"jsonrpc": "2.0", "id": 3, "method": "tools/call", "params": {
            "name": "create_session", "arguments": {"example": "museum"}}},
    ]
    stdin = "".join(json.dumps(m) + "\n" for m in messages)
    done = subprocess.run([BINARY, "mcp", "--database", database, "--body-limit", "500"], input=stdin,
                          capture_output=True, text=True, timeout=60)
    lines = [line for line in done.stdout.splitlines() if line]
    check(len(lines) == 3, f"three responses on stdout: {done.stdout!r}")
    responses = {}
    for line in lines:
        message = json.loads(line)
        check(message["jsonrpc"] == "2.0", line)
        responses[message["id"]] = message["result"]
    call = responses[2]
    check(call["isError"] is True and call["content"][0]["text"] == 'no session "missing"', call)
    # Over standard input and output the models are held to the body limit.
    big = responses[3]
    check(big["isError"] is True and big["content"][0]["text"].startswith("the models take "), big)
    check("serving MCP" in done.stderr, f"logs go to standard error: {done.stderr!r}")
    print("stdio: standard output carries protocol messages only, body limit: ok")


async def scenario_session(client, base):
    """A session of a scenario posted over HTTP, started and answered over
    MCP: it asks what `solve` asks of the same models."""
    robot, humans = museum()
    status, scenario = http("POST", f"{base}/v1/scenarios", {"robot": robot, "humans": humans}, TOKEN)
    check(status == 202, f"scenario: {status} {scenario}")
    status, scenario = http("GET", f"{base}/v1/scenarios/{scenario['id']}?wait=25", token=TOKEN)
    check(scenario["status"] == "awaiting_answer", scenario)
    created = await ok(client, "create_session", {"scenario": scenario["id"]})
    check(created["status"] == "awaiting_answer" and created["scenario"] == scenario["id"], created)
    check(created["prior_version"] == 0, created)
    asked, subgoals, body = [], {"bridge"}, created
    while body["status"] == "awaiting_answer":
        state = body["next_query"]["state"]
        asked.append(state)
        body = await ok(client, "answer", {"session_id": created["id"], "state": state,
                                           "is_subgoal": state in subgoals})
    queries, expected = solve(subgoals)
    check(asked == queries and body["outcome"] == expected, f"asked {asked}, solve asks {queries}")
    text = await error(client, "create_session", {"scenario": scenario["id"], "example": "museum"})
    check(text.startswith("/scenario: "), text)
    missing = "00000000-0000-0000-0000-000000000000"
    text = await error(client, "create_session", {"scenario": missing})
    status, problem = http("POST", f"{base}/v1/sessions", {"scenario": missing}, TOKEN)
    check(status == 404 and problem["detail"] == text, f"{problem} vs {text}")
    # A scenario with conditions: create_session joins as a participant
    # does, in the scenario's permuted blocks.
    conditions = [{"name": "declared"}, {"name": "asks_all", "options": {"strategy": "query_all"}}]
    status, study = http("POST", f"{base}/v1/scenarios",
                         {"robot": robot, "humans": humans, "conditions": conditions}, TOKEN)
    check(status == 202, f"scenario: {status} {study}")
    http("GET", f"{base}/v1/scenarios/{study['id']}?wait=25", token=TOKEN)
    for block in range(3):
        given = [(await ok(client, "create_session", {"scenario": study["id"]}))["condition"] for _ in range(2)]
        check(sorted(given) == ["asks_all", "declared"], f"block {block}: {given}")


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


async def over_http(database):
    port = free_port()
    base = f"http://127.0.0.1:{port}"
    server = subprocess.Popen(
        [BINARY, "serve", "--addr", f"127.0.0.1:{port}", "--database", database,
         "--api-token", TOKEN, "--body-limit", "200000"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        for _ in range(200):
            try:
                urllib.request.urlopen(f"{base}/readyz")
                break
            except OSError:
                await asyncio.sleep(0.05)
        # Without the token, `/mcp` is refused like `/v1`.
        plain = urllib.request.Request(f"{base}/mcp", data=b"{}", method="POST",
                                       headers={"content-type": "application/json"})
        try:
            urllib.request.urlopen(plain)
            check(False, "no token, no MCP")
        except urllib.error.HTTPError as e:
            check(e.code == 401, f"401 without the token, got {e.code}")
        # The body limit holds on `/mcp` too.
        big = urllib.request.Request(
            f"{base}/mcp", data=b" " * 300000, method="POST",
            headers={"content-type": "application/json", "accept": "application/json, text/event-stream",
                     "authorization": f"Bearer {TOKEN}"})
        try:
            urllib.request.urlopen(big)
            check(False, "an oversized body is refused")
        except urllib.error.HTTPError as e:
            check(e.code == 413, f"413 past the body limit, got {e.code}")

        http_client = create_mcp_http_client(headers={"authorization": f"Bearer {TOKEN}"})
        async with Client(streamable_http_client(f"{base}/mcp", http_client=http_client)) as client:
            await list_and_check_tools(client)
            session_id = await whole_session(client, {"bridge"})
            # A session made over MCP is the same one HTTP serves.
            status, body = http("GET", f"{base}/v1/sessions/{session_id}", token=TOKEN)
            check(status == 200 and body == await ok(client, "get_session", {"session_id": session_id}),
                  "HTTP and MCP show the same session")
            open_id, step = await errors(client, base)
            # An answer over HTTP, then the opposite over MCP: one at a
            # time, and the second is refused as HTTP would refuse it.
            status, _ = http("POST", f"{base}/v1/sessions/{open_id}/answers",
                             {"state": step["state"], "is_subgoal": True}, TOKEN)
            check(status == 200, f"HTTP answer: {status}")
            text = await error(client, "answer", {"session_id": open_id, "state": step["state"],
                                                  "is_subgoal": False})
            status, problem = http("POST", f"{base}/v1/sessions/{open_id}/answers",
                                   {"state": step["state"], "is_subgoal": False}, TOKEN)
            check(status == 409 and problem["detail"] == text, f"{problem} vs {text}")
            again = await ok(client, "answer", {"session_id": open_id, "state": step["state"],
                                                "is_subgoal": True})
            check(again["answers"] == [{"state": step["state"], "is_subgoal": True}], again["answers"])
            # A change of mind over MCP is the session HTTP serves.
            changed = await ok(client, "change_answer", {"session_id": open_id, "state": step["state"],
                                                         "not_sure": True})
            check(changed["answers"] == [{"state": step["state"], "not_sure": True}], changed["answers"])
            status, body = http("GET", f"{base}/v1/sessions/{open_id}", token=TOKEN)
            check(status == 200 and body == changed, "HTTP shows the change made over MCP")
            withdrawn = await ok(client, "change_answer", {"session_id": open_id, "state": step["state"],
                                                           "withdraw": True})
            check(withdrawn["answers"] == [], withdrawn["answers"])
            unsure = await ok(client, "answer", {"session_id": open_id, "state": step["state"],
                                                 "not_sure": True})
            check(unsure["answers"] == [{"state": step["state"], "not_sure": True}], unsure["answers"])
            text = await error(client, "change_answer", {"session_id": open_id, "state": step["state"],
                                                         "withdraw": False})
            check(text.startswith("/withdraw: "), text)
            await scenario_session(client, base)
        print("streamable HTTP: token, body limit, whole session, errors, both faces agree, "
              "scenarios: ok")
    finally:
        server.terminate()
        server.wait(timeout=30)


async def main():
    with tempfile.TemporaryDirectory() as work:
        await over_stdio(f"sqlite://{work}/stdio.db")
        raw_stdio_lines(f"sqlite://{work}/raw.db")
        await over_http(f"sqlite://{work}/http.db")


if __name__ == "__main__":
    asyncio.run(main())
