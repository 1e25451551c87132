// The public HTTP API as the page uses it: a worked example for front-end
// authors. Waiting uses `?wait=` with `If-None-Match` (an EventSource
// cannot send the bearer token that `--api-token` asks for).
//
// Every call bypasses the browser's HTTP cache (`cache: "no-store"`): a
// cached session body would make the browser add its own `If-None-Match`
// to a held read, and a finished session, which never changes, would then
// be held for the whole wait. The only conditional reads are the ones this
// page makes itself, with the tag it was given.

const TOKEN_KEY = "implicit-goals:token";

/**
 * An error answer: its status, the sentences of its problem body, and its
 * validation errors as `[{pointer, message}]` (empty when it has none).
 */
export class ApiError extends Error {
  constructor(status, problem) {
    const errors = (problem && Array.isArray(problem.errors)) ? problem.errors.filter((e) => e && typeof e.message === "string") : [];
    const sentences = errors.length
      ? errors.map((e) => `${e.pointer || "the body"}: ${e.message}`)
      : [(problem && problem.detail) || `the service answered ${status}`];
    super(sentences.join("; "));
    this.status = status;
    this.type = (problem && problem.type) || null;
    this.sentences = sentences;
    this.errors = errors;
  }
}

export function token() {
  return sessionStorage.getItem(TOKEN_KEY);
}

export function setToken(value) {
  sessionStorage.setItem(TOKEN_KEY, value);
}

/**
 * One request. `key`: a join key or a session key, sent instead of the
 * operator's token (a participant has no token).
 */
async function call(method, path, { body, headers = {}, key = null } = {}) {
  const all = { ...headers };
  const saved = key || token();
  if (saved) all.authorization = `Bearer ${saved}`;
  if (body !== undefined) all["content-type"] = "application/json";
  const response = await fetch(path, {
    method,
    headers: all,
    cache: "no-store",
    body: body === undefined ? undefined : JSON.stringify(body),
  });
  if (response.status >= 400) {
    let problem = null;
    try { problem = await response.json(); } catch { /* not JSON */ }
    throw new ApiError(response.status, problem);
  }
  return response;
}

const sessionPath = (id) => `/v1/sessions/${encodeURIComponent(id)}`;

/** Creates a session; its body. */
export async function createSession(request) {
  return (await call("POST", "/v1/sessions", { body: request })).json();
}

/** The session as it is now, never held: {body, etag}. The first read of a session. */
export async function readSession(id, key = null) {
  const response = await call("GET", sessionPath(id), { key });
  return { body: await response.json(), etag: response.headers.get("etag") };
}

/**
 * The session once it differs from `etag`, the tag this page was given
 * (or after 25 s, then `body` is null): {body, etag}.
 */
export async function nextChange(id, etag, key = null) {
  const headers = etag ? { "if-none-match": etag } : {};
  const response = await call("GET", `${sessionPath(id)}?wait=25`, { headers, key });
  if (response.status === 304) return { body: null, etag };
  return { body: await response.json(), etag: response.headers.get("etag") };
}

/**
 * Answers about a candidate (`value`: true, false or NOT_SURE); the
 * session after it. `responseMs`: the person's time from seeing the
 * question to answering, when measured.
 */
export async function answer(id, state, value, { key = null, responseMs = null } = {}) {
  const body = { state, ...given(value) };
  if (Number.isInteger(responseMs) && responseMs >= 0 && responseMs <= 86400000) body.response_ms = responseMs;
  return (await call("POST", `${sessionPath(id)}/answers`, { body, key })).json();
}

/** An answer's value: `true`, `false`, or this. */
export const NOT_SURE = "not_sure";

/** The fields of an answer of `value`. */
const given = (value) => (value === NOT_SURE ? { not_sure: true } : { is_subgoal: value });

/** The value of an entry of a session's `answers`. */
export const valueOf = (entry) => (entry.not_sure ? NOT_SURE : entry.is_subgoal);

/** Sets the answer about `state` to `value`, replacing the one before; the session after. */
export async function changeAnswer(id, state, value, { key = null, responseMs = null } = {}) {
  const path = `${sessionPath(id)}/answers/${encodeURIComponent(state)}`;
  const body = given(value);
  if (Number.isInteger(responseMs) && responseMs >= 0 && responseMs <= 86400000) body.response_ms = responseMs;
  return (await call("PUT", path, { body, key })).json();
}

/** Takes back the answer about `state`, which is unknown again; the session after. */
export async function withdrawAnswer(id, state, { key = null } = {}) {
  return (await call("DELETE", `${sessionPath(id)}/answers/${encodeURIComponent(state)}`, { key })).json();
}

/**
 * The request a session was created with (its models and options); with
 * `models` "tabular", models from other tools as the service read them.
 * With the session's `key` (a scenario that shows its drawing), the
 * robot's model alone.
 */
export async function sessionRequest(id, models = "as_posted", key = null) {
  return (await call("GET", `${sessionPath(id)}/request?models=${models}`, { key })).json();
}

/** Every candidate's question and explanation, once computed. */
export async function questions(id, key = null) {
  return (await call("GET", `${sessionPath(id)}/questions`, { key })).json();
}

/** The bundled examples: {museum: {robot, humans}, grid: {...}}. */
export async function examples() {
  return (await call("GET", "/assets/examples.json")).json();
}

// ------------------------------------------------------------ scenarios

const scenarioPath = (id) => `/v1/scenarios/${encodeURIComponent(id)}`;

/** Creates a scenario (one task computed once, for many sessions); its body. */
export async function createScenario(request) {
  return (await call("POST", "/v1/scenarios", { body: request })).json();
}

/**
 * The scenario: at once without `etag` and `wait`; with `wait`, held while
 * it computes; with `etag`, held until it differs from it (or after 25 s,
 * then `body` is null). {body, etag}.
 */
export async function readScenario(id, { etag = null, wait = false } = {}) {
  const headers = etag ? { "if-none-match": etag } : {};
  const response = await call("GET", `${scenarioPath(id)}${wait || etag ? "?wait=25" : ""}`, { headers });
  if (response.status === 304) return { body: null, etag };
  return { body: await response.json(), etag: response.headers.get("etag") };
}

/** The scenario's models and options, in a form the drawing reads with `models` "tabular". */
export async function scenarioRequest(id, models = "as_posted") {
  return (await call("GET", `${scenarioPath(id)}/request?models=${models}`)).json();
}

/** Starts a session of the scenario; its body. */
export async function joinScenario(id) {
  return (await call("POST", "/v1/sessions", { body: { scenario: id } })).json();
}

/** Closes the scenario to new participants; its body. */
export async function closeScenario(id) {
  return (await call("POST", `${scenarioPath(id)}/close`)).json();
}

/** What a participant sees of a scenario before joining, with its join key. */
export async function joinView(id, key) {
  return (await call("GET", `${scenarioPath(id)}/join`, { key })).json();
}

/**
 * Joins a scenario with its join key: `fields` are `participant`,
 * `parameters` and `consent`. The session's body, with its `session_key`.
 */
export async function join(id, key, fields) {
  return (await call("POST", "/v1/sessions", { body: { scenario: id, ...fields }, key })).json();
}

/** The `rel="next"` address of a `Link` header, or null. */
function nextLink(header) {
  for (const part of (header || "").split(",")) {
    const match = /^\s*<([^>]*)>\s*;(.*)$/.exec(part);
    if (match && /\brel="?next"?/.test(match[2])) return match[1];
  }
  return null;
}

/**
 * The scenario's finished and abandoned sessions, oldest first, every page
 * followed: the text of each page, as NDJSON or (`csv`) as CSV; with
 * `participants` (`pseudonymised`, `omit`), `shape` (`answers`) and
 * `status` (`all`: the sessions in progress too).
 */
export async function studyPages(id, csv = false, { participants = null, shape = null, status = null } = {}) {
  const pages = [];
  const choices = [participants && `participants=${participants}`, shape && `shape=${shape}`, status && `status=${status}`].filter(Boolean);
  let path = `${scenarioPath(id)}/sessions?limit=1000${choices.map((c) => `&${c}`).join("")}`;
  for (let guard = 0; path && guard < 10000; guard++) {
    const response = await call("GET", path, { headers: { accept: csv ? "text/csv" : "application/x-ndjson" } });
    pages.push(await response.text());
    path = nextLink(response.headers.get("link"));
  }
  return pages;
}

/**
 * The scenario's finished sessions, oldest first, as objects, read again
 * from where `known` (what an earlier call returned) left off: its full
 * pages are kept and only the pages after them are read. A session that
 * finished inside a kept page since is missed until `again` reads every
 * page anew.
 */
export async function studyRows(id, known = null, again = false) {
  const first = `${scenarioPath(id)}/sessions?limit=1000&status=finished`;
  const kept = known && !again ? known : { settled: [], resume: first };
  const settled = [...kept.settled];
  let tail = [];
  let resume = kept.resume;
  let path = resume;
  for (let guard = 0; path && guard < 10000; guard++) {
    const response = await call("GET", path, { headers: { accept: "application/x-ndjson" } });
    const rows = (await response.text()).split("\n").filter((line) => line.trim()).map((line) => JSON.parse(line));
    const next = nextLink(response.headers.get("link"));
    if (next) {
      settled.push(...rows);
      resume = next;
    } else {
      tail = rows;
    }
    path = next;
  }
  return { settled, resume, rows: settled.concat(tail) };
}
