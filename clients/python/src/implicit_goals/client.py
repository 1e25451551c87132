"""The HTTP API as methods: one per route, each returning the parsed body
(or text, for the routes that answer text), and every error an exception
that carries the problem body."""

from __future__ import annotations

import json
import urllib.error
import urllib.parse
import urllib.request
from typing import Any, Dict, Iterator, List, Mapping, Optional, Tuple

Json = Dict[str, Any]


class ProblemError(Exception):
    """The service answered with an error: `status`, and its
    `application/problem+json` body in `problem` (`title`, `detail`, and
    for a 422 `errors`, each with the `pointer` of the field)."""

    def __init__(self, status: int, problem: Json):
        self.status = status
        self.problem = problem
        detail = problem.get("detail") or problem.get("title") or ""
        super().__init__(f"{status}: {detail}")

    @property
    def errors(self) -> List[Json]:
        """The fields a 422 points at, each `{"pointer", "message"}`."""
        return list(self.problem.get("errors") or [])


class Event(Tuple[str, Optional[str], Any]):
    """One Server-Sent Event: its name, its id and its data (parsed)."""

    @property
    def name(self) -> str:
        return self[0]

    @property
    def id(self) -> Optional[str]:
        return self[1]

    @property
    def data(self) -> Any:
        return self[2]


class Client:
    """A client of one service, at `base_url` (e.g. `http://127.0.0.1:8080`).

    `token` is sent as the bearer key of every request: the operator's API
    token, a scenario's join key (to `join` as a participant) or a
    session's `session_key` (to answer that session alone; `join` returns
    it). Use one client per key."""

    def __init__(self, base_url: str, token: Optional[str] = None, timeout: float = 60.0):
        self.base_url = base_url.rstrip("/")
        self.token = token
        self.timeout = timeout
        # The last answer's headers, by lower-case name (`etag`, ...).
        self.last_headers: Mapping[str, str] = {}

    # The one place requests are made.
    def _send(
        self,
        method: str,
        path: str,
        body: Any = None,
        query: Optional[Mapping[str, Any]] = None,
        headers: Optional[Mapping[str, str]] = None,
    ) -> Tuple[int, Mapping[str, str], bytes]:
        url = self.base_url + path
        given = {k: v for k, v in (query or {}).items() if v is not None}
        if given:
            url += "?" + urllib.parse.urlencode(given)
        sent = dict(headers or {})
        if self.token:
            sent["authorization"] = f"Bearer {self.token}"
        data = None
        if body is not None:
            data = json.dumps(body).encode()
            sent["content-type"] = "application/json"
        request = urllib.request.Request(url, data=data, method=method, headers=sent)
        try:
            with urllib.request.urlopen(request, timeout=self.timeout) as response:
                self.last_headers = {k.lower(): v for k, v in response.headers.items()}
                return response.status, self.last_headers, response.read()
        except urllib.error.HTTPError as error:
            self.last_headers = {k.lower(): v for k, v in error.headers.items()}
            raw = error.read()
            if error.code == 304:
                return 304, self.last_headers, raw
            try:
                problem = json.loads(raw)
            except ValueError:
                problem = {"title": error.reason, "detail": raw.decode(errors="replace")}
            raise ProblemError(error.code, problem) from None

    def _json(self, method: str, path: str, body: Any = None, **options: Any) -> Any:
        status, _, raw = self._send(method, path, body, **options)
        return json.loads(raw) if raw and status != 304 else None

    def _text(self, path: str, query: Optional[Mapping[str, Any]] = None) -> str:
        return self._send("GET", path, query=query)[2].decode()

    # Sessions.
    def create_session(
        self,
        robot: Json,
        humans: List[Json],
        options: Optional[Json] = None,
        idempotency_key: Optional[str] = None,
    ) -> Json:
        """`POST /v1/sessions`: the session, still computing (202)."""
        body: Json = {"robot": robot, "humans": humans}
        if options is not None:
            body["options"] = options
        headers = {"idempotency-key": idempotency_key} if idempotency_key else None
        return self._json("POST", "/v1/sessions", body, headers=headers)

    def session(self, session_id: str, wait: Optional[int] = None) -> Json:
        """`GET /v1/sessions/{id}`, held up to `wait` seconds while it
        computes."""
        return self._json("GET", f"/v1/sessions/{session_id}", query={"wait": wait})

    def session_if_changed(self, session_id: str, etag: str, wait: Optional[int] = None) -> Optional[Json]:
        """`GET /v1/sessions/{id}` with `If-None-Match: etag`, held up to
        `wait` seconds until the body changes: `None` if it did not."""
        headers = {"if-none-match": etag}
        return self._json("GET", f"/v1/sessions/{session_id}", query={"wait": wait}, headers=headers)

    def wait_computed(self, session_id: str) -> Json:
        """The session once it is no longer queued or computing."""
        while True:
            body = self.session(session_id, wait=25)
            if body["status"] not in ("queued", "computing"):
                return body

    def delete_session(self, session_id: str) -> None:
        """`DELETE /v1/sessions/{id}`."""
        self._send("DELETE", f"/v1/sessions/{session_id}")

    def query(self, session_id: str, wait: Optional[int] = None) -> Optional[Json]:
        """`GET /v1/sessions/{id}/query`: the next question, or `None` while
        it still computes (202)."""
        status, _, raw = self._send("GET", f"/v1/sessions/{session_id}/query", query={"wait": wait})
        return json.loads(raw) if status == 200 else None

    def answer(
        self,
        session_id: str,
        state: str,
        is_subgoal: Optional[bool] = None,
        not_sure: bool = False,
        response_ms: Optional[int] = None,
    ) -> Json:
        """`POST /v1/sessions/{id}/answers`: yes or no (`is_subgoal`), or
        `not_sure=True`; the session after it."""
        body = _answer_body(is_subgoal, not_sure, response_ms)
        body["state"] = state
        return self._json("POST", f"/v1/sessions/{session_id}/answers", body)

    def change_answer(
        self,
        session_id: str,
        state: str,
        is_subgoal: Optional[bool] = None,
        not_sure: bool = False,
        if_match: Optional[str] = None,
        response_ms: Optional[int] = None,
    ) -> Json:
        """`PUT /v1/sessions/{id}/answers/{state}`: the answer set anew."""
        headers = {"if-match": if_match} if if_match else None
        body = _answer_body(is_subgoal, not_sure, response_ms)
        path = f"/v1/sessions/{session_id}/answers/{urllib.parse.quote(state, safe='')}"
        return self._json("PUT", path, body, headers=headers)

    def withdraw_answer(self, session_id: str, state: str, if_match: Optional[str] = None) -> Json:
        """`DELETE /v1/sessions/{id}/answers/{state}`: unknown again."""
        headers = {"if-match": if_match} if if_match else None
        path = f"/v1/sessions/{session_id}/answers/{urllib.parse.quote(state, safe='')}"
        return self._json("DELETE", path, headers=headers)

    def policy(self, session_id: str) -> Json:
        """`GET /v1/sessions/{id}/policy`: the outcome with its policy."""
        return self._json("GET", f"/v1/sessions/{session_id}/policy")

    def questions(self, session_id: str) -> List[Json]:
        """`GET /v1/sessions/{id}/questions`: every candidate in words."""
        return self._json("GET", f"/v1/sessions/{session_id}/questions")

    def request(self, session_id: str, models: Optional[str] = None) -> Json:
        """`GET /v1/sessions/{id}/request` (`models="tabular"` for models of
        other tools' forms as they were read)."""
        return self._json("GET", f"/v1/sessions/{session_id}/request", query={"models": models})

    def events(self, session_id: str, last_event_id: Optional[str] = None) -> Iterator[Event]:
        """`GET /v1/sessions/{id}/events`, until the stream ends."""
        return self._events(f"/v1/sessions/{session_id}/events", last_event_id)

    # Scenarios.
    def create_scenario(self, robot: Json, humans: List[Json], **fields: Any) -> Json:
        """`POST /v1/scenarios`, with any of its other fields (`options`,
        `name`, `learn`, `conditions`, ...)."""
        return self._json("POST", "/v1/scenarios", {"robot": robot, "humans": humans, **fields})

    def scenario(self, scenario_id: str, wait: Optional[int] = None) -> Json:
        """`GET /v1/scenarios/{id}`."""
        return self._json("GET", f"/v1/scenarios/{scenario_id}", query={"wait": wait})

    def delete_scenario(self, scenario_id: str) -> None:
        """`DELETE /v1/scenarios/{id}`."""
        self._send("DELETE", f"/v1/scenarios/{scenario_id}")

    def join(self, scenario_id: str, **participant: Any) -> Json:
        """`POST /v1/sessions` with `scenario`: one more person answering
        (`participant`, `attributes`, `consent`, `name` as the API takes
        them); the session with its `session_key`."""
        return self._json("POST", "/v1/sessions", {"scenario": scenario_id, **participant})

    def scenario_rows(self, scenario_id: str, **query: Any) -> List[Json]:
        """`GET /v1/scenarios/{id}/sessions` (`status`, `shape`,
        `participants`, `after`, `limit` as the API takes them): one page of
        the study's rows, parsed from NDJSON (the next page's address is in
        `last_headers["link"]`)."""
        text = self._text(f"/v1/scenarios/{scenario_id}/sessions", query)
        return [json.loads(line) for line in text.splitlines() if line.strip()]

    def scenario_csv(self, scenario_id: str, **query: Any) -> str:
        """The same rows as CSV text (`Accept: text/csv`)."""
        path = f"/v1/scenarios/{scenario_id}/sessions"
        return self._send("GET", path, query=query, headers={"accept": "text/csv"})[2].decode()

    def scenario_prior(self, scenario_id: str, version: Optional[int] = None) -> Json:
        """`GET /v1/scenarios/{id}/prior`."""
        return self._json("GET", f"/v1/scenarios/{scenario_id}/prior", query={"version": version})

    def scenario_request(self, scenario_id: str) -> Json:
        """`GET /v1/scenarios/{id}/request`."""
        return self._json("GET", f"/v1/scenarios/{scenario_id}/request")

    def scenario_events(self, scenario_id: str, last_event_id: Optional[str] = None) -> Iterator[Event]:
        """`GET /v1/scenarios/{id}/events`, until the stream ends."""
        return self._events(f"/v1/scenarios/{scenario_id}/events", last_event_id)

    def join_view(self, scenario_id: str) -> Json:
        """`GET /v1/scenarios/{id}/join`: what a participant is shown."""
        return self._json("GET", f"/v1/scenarios/{scenario_id}/join")

    def close_scenario(self, scenario_id: str) -> Json:
        """`POST /v1/scenarios/{id}/close`: no more joins."""
        return self._json("POST", f"/v1/scenarios/{scenario_id}/close")

    def replace_join_key(self, scenario_id: str) -> Json:
        """`POST /v1/scenarios/{id}/join-key`: a new join key, the old one
        refused from now on."""
        return self._json("POST", f"/v1/scenarios/{scenario_id}/join-key")

    # The service.
    def healthz(self) -> Json:
        """`GET /healthz`."""
        return self._json("GET", "/healthz")

    def readyz(self) -> Json:
        """`GET /readyz`: whether the database answers."""
        return self._json("GET", "/readyz")

    def metrics(self) -> str:
        """`GET /metrics`, in Prometheus' text format."""
        return self._text("/metrics")

    def openapi(self) -> str:
        """`GET /openapi.yaml`."""
        return self._text("/openapi.yaml")

    def _events(self, path: str, last_event_id: Optional[str]) -> Iterator[Event]:
        headers = {"accept": "text/event-stream"}
        if last_event_id is not None:
            headers["last-event-id"] = last_event_id
        if self.token:
            headers["authorization"] = f"Bearer {self.token}"
        request = urllib.request.Request(self.base_url + path, headers=headers)
        try:
            response = urllib.request.urlopen(request, timeout=self.timeout)
        except urllib.error.HTTPError as error:
            raise ProblemError(error.code, json.loads(error.read() or b"{}")) from None
        with response:
            name, event_id, data = "message", None, []
            for raw in response:
                line = raw.decode().rstrip("\r\n")
                if line.startswith(":"):
                    continue
                if not line:
                    if data:
                        yield Event((name, event_id, json.loads("\n".join(data))))
                    name, data = "message", []
                    continue
                field, _, value = line.partition(":")
                value = value[1:] if value.startswith(" ") else value
                if field == "event":
                    name = value
                elif field == "id":
                    event_id = value
                elif field == "data":
                    data.append(value)


def _answer_body(is_subgoal: Optional[bool], not_sure: bool, response_ms: Optional[int]) -> Json:
    if (is_subgoal is None) == (not not_sure):
        raise ValueError("give is_subgoal or not_sure=True, exactly one")
    body: Json = {"not_sure": True} if not_sure else {"is_subgoal": is_subgoal}
    if response_ms is not None:
        body["response_ms"] = response_ms
    return body
