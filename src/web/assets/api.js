// The public HTTP API (docs/api.md), as the page uses it: a worked example for
// front-end authors. Waiting uses `?wait=` with `If-None-Match` (an
// EventSource cannot send the bearer token that `--api-token` asks for).

const TOKEN_KEY = "implicit-goals:token";

/** An error answer: its status and the sentences of its problem body. */
export class ApiError extends Error {
  constructor(status, problem) {
    const sentences = (problem && Array.isArray(problem.errors) && problem.errors.length)
      ? problem.errors.map((e) => `${e.pointer || "the body"}: ${e.message}`)
      : [(problem && problem.detail) || `the service answered ${status}`];
    super(sentences.join("; "));
    this.status = status;
    this.sentences = sentences;
  }
}

export function token() {
  return sessionStorage.getItem(TOKEN_KEY);
}

export function setToken(value) {
  sessionStorage.setItem(TOKEN_KEY, value);
}

async function call(method, path, { body, headers = {} } = {}) {
  const all = { ...headers };
  const saved = token();
  if (saved) all.authorization = `Bearer ${saved}`;
  if (body !== undefined) all["content-type"] = "application/json";
  const response = await fetch(path, {
    method,
    headers: all,
    body: body === undefined ? undefined : JSON.stringify(body),
  });
  if (response.status >= 400) {
    let problem = null;
    try { problem = await response.json(); } catch { /* not JSON */ }
    throw new ApiError(response.status, problem);
  }
  return response;
}

/** Creates a session; its body. */
export async function createSession(request) {
  return (await call("POST", "/v1/sessions", { body: request })).json();
}

/** The session once it differs from `etag` (or after 25 s): {body, etag}. */
export async function nextChange(id, etag) {
  const headers = etag ? { "if-none-match": etag } : {};
  const response = await call("GET", `/v1/sessions/${encodeURIComponent(id)}?wait=25`, { headers });
  if (response.status === 304) return { body: null, etag };
  return { body: await response.json(), etag: response.headers.get("etag") };
}

/** Answers about a candidate; the session after it. */
export async function answer(id, state, isSubgoal) {
  const path = `/v1/sessions/${encodeURIComponent(id)}/answers`;
  return (await call("POST", path, { body: { state, is_subgoal: isSubgoal } })).json();
}

/**
 * The request a session was created with (its models and options); with
 * `models` "tabular", models from other tools as the service read them.
 */
export async function sessionRequest(id, models = "as_posted") {
  return (await call("GET", `/v1/sessions/${encodeURIComponent(id)}/request?models=${models}`)).json();
}

/** Every candidate's question and explanation (docs/api.md, Questions), once computed. */
export async function questions(id) {
  return (await call("GET", `/v1/sessions/${encodeURIComponent(id)}/questions`)).json();
}

/** The bundled examples: {museum: {robot, humans}, grid: {...}}. */
export async function examples() {
  return (await call("GET", "/assets/examples.json")).json();
}
