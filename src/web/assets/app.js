// The page: pick or load models, start a session, follow it, answer, see
// the policy. Routes: `#/` (start) and `#/sessions/{id}` (a session; its
// models are kept for this tab so a reload draws it again).
import { ApiError, answer, createSession, examples, nextChange, questions, sessionRequest, setToken } from "./api.js";
import { draw } from "./draw.js";

const $ = (id) => document.getElementById(id);
const MODEL_KEY = (id) => `implicit-goals:model:${id}`;

let following = null; // the id of the session being followed
let current = null; // {id, body, request}
let stepIndex = 0;
let pendingAction = null; // retried after a token is given

function show(id, visible) {
  $(id).hidden = !visible;
}

function showErrors(error) {
  const list = $("error-list");
  list.replaceChildren();
  const sentences = error instanceof ApiError ? error.sentences : [String(error.message || error)];
  for (const sentence of sentences) {
    const item = document.createElement("li");
    item.textContent = sentence;
    list.appendChild(item);
  }
  show("errors", true);
  $("errors").focus?.();
}

function clearErrors() {
  show("errors", false);
}

/** Runs `action`; a 401 asks for the token and runs it again after. */
async function guarded(action) {
  try {
    clearErrors();
    await action();
  } catch (error) {
    if (error instanceof ApiError && error.status === 401) {
      pendingAction = action;
      show("token-panel", true);
      $("token-input").focus();
    } else {
      showErrors(error);
    }
  }
}

async function readFile(input) {
  const file = input.files[0];
  if (!file) throw new Error(`${input.labels[0].textContent}: choose a file`);
  return parseJson(await file.text(), file.name);
}

function parseJson(content, name) {
  try {
    return JSON.parse(content);
  } catch (error) {
    throw new Error(`${name}: not JSON (${error.message})`);
  }
}

let dropped = null; // files dropped on the page: [robot, humans]

async function startRequest() {
  let robot;
  let humans;
  const example = $("example").value;
  if (example === "files") {
    if (dropped) [robot, humans] = dropped;
    else [robot, humans] = [await readFile($("robot-file")), await readFile($("humans-file"))];
  } else {
    ({ robot, humans } = (await examples())[example]);
  }
  const prior = $("prior").value.trim();
  const options = {
    achievement: $("achievement").value,
    strategy: $("strategy").value,
    discount: Number($("discount").value),
    prior: prior === "frequency" ? prior : Number(prior),
    cost: Number($("cost").value),
  };
  return { robot, humans, options };
}

async function start(event) {
  event.preventDefault();
  await guarded(async () => {
    const request = await startRequest();
    const body = await createSession(request);
    sessionStorage.setItem(MODEL_KEY(body.id), JSON.stringify(request));
    location.hash = `#/sessions/${body.id}`;
  });
}

function candidateIds(body) {
  return new Set((body.candidates || []).map((c) => c.state));
}

/** The policy steps of an outcome: rules grouped by visited set or progress. */
function steps(outcome) {
  const policyOf = outcome.kind === "achievable" ? outcome : outcome.best_effort;
  if (!policyOf) return [];
  const groups = new Map();
  for (const rule of policyOf.policy.rules) {
    const key = "progress" in rule ? `step ${rule.progress} of the order` : `visited: ${rule.visited.length ? rule.visited.join(", ") : "none yet"}`;
    if (!groups.has(key)) groups.set(key, []);
    groups.get(key).push(rule);
  }
  return [...groups.entries()].map(([label, rules]) => ({ label, rules }));
}

function labelOf(body, state) {
  const found = (body.candidates || []).find((c) => c.state === state);
  return found ? found.label : state;
}

function render() {
  if (!current) return;
  const { body, request } = current;
  show("start-panel", false);
  show("session-panel", true);
  const progress = body.progress ? ` (${body.progress.phase}: ${body.progress.done} of ${body.progress.total})` : "";
  const said = {
    queued: "Waiting for a worker",
    computing: "Computing",
    awaiting_answer: "A question is waiting for you",
    finished: "Finished",
    failed: `Failed: ${body.failure}`,
  }[body.status];
  $("status").textContent = said + (body.status === "computing" || body.status === "queued" ? progress : "");

  const query = body.next_query;
  show("question-panel", Boolean(query));
  if (query) {
    $("question").textContent = query.question;
    $("explanation").textContent = query.explanation;
    $("remaining").textContent = `About ${query.expected_remaining_cost.toFixed(2)} more questions expected (${query.asked_so_far} asked so far).`;
  }

  const outcome = body.outcome;
  show("outcome-panel", Boolean(outcome));
  let rules = [];
  if (outcome) {
    const all = steps(outcome);
    stepIndex = Math.min(stepIndex, Math.max(0, all.length - 1));
    if (outcome.kind === "achievable") {
      $("outcome").textContent = `Every true subgoal is honoured: the route passes ${outcome.subgoals.map((s) => labelOf(body, s)).join(", ") || "no extra state"}; value ${outcome.value.toFixed(4)}${outcome.value_exact ? "" : " (an ordered policy's value)"}.`;
    } else {
      const best = outcome.best_effort;
      $("outcome").textContent = `No policy honours all of ${outcome.confirmed.map((s) => labelOf(body, s)).join(", ")}: ${outcome.unachievable_core.map((s) => labelOf(body, s)).join(" and ")} cannot be had together. ${best ? `Best effort: ${best.subgoals.map((s) => labelOf(body, s)).join(", ") || "no subgoal"}, value ${best.value.toFixed(4)}.` : "No best effort either."}`;
    }
    show("steps", all.length > 1);
    if (all.length) {
      $("step-label").textContent = `${all[stepIndex].label} (${stepIndex + 1} of ${all.length})`;
      rules = all[stepIndex].rules;
    }
  }

  const list = $("candidates");
  list.replaceChildren();
  const unachievable = new Set(body.unachievable || []);
  const answers = new Map((body.answers || []).map((a) => [a.state, a.is_subgoal]));
  for (const c of body.candidates || []) {
    const item = document.createElement("li");
    const name = document.createElement("span");
    const words = current.questions?.get(c.state);
    name.textContent = `${c.label}${unachievable.has(c.state) ? " (unachievable)" : ""}${answers.has(c.state) ? (answers.get(c.state) ? ": yes" : ": no") : ""}`;
    item.appendChild(name);
    if (words) {
      const why = document.createElement("span");
      why.className = "why";
      why.textContent = words.explanation;
      item.appendChild(why);
    }
    if (body.status === "awaiting_answer" && !answers.has(c.state)) {
      for (const [word, value] of [["yes", true], ["no", false]]) {
        const button = document.createElement("button");
        button.type = "button";
        button.textContent = word;
        button.setAttribute("aria-label", `${word} to ${c.label}`);
        button.addEventListener("click", () => reply(c.state, value));
        item.appendChild(button);
      }
    }
    list.appendChild(item);
  }

  const drawing = $("drawing");
  drawing.replaceChildren();
  if (request) {
    const onChoose = body.status === "awaiting_answer" ? choose : null;
    const asked = body.next_query ? body.next_query.state : null;
    drawing.appendChild(draw(request.robot, { candidates: candidateIds(body), unachievable, answers, asked, rules, onChoose }));
  } else {
    const note = document.createElement("p");
    note.textContent = "The models of this session could not be read, so there is no drawing.";
    drawing.appendChild(note);
  }
}

/** A candidate chosen on the drawing: ask about it. */
function choose(state) {
  const label = labelOf(current.body, state);
  const yes = confirm(`Do you want the route to pass through ${label}? OK for yes, Cancel for no.`);
  reply(state, yes);
}

async function reply(state, isSubgoal) {
  if (!current) return;
  await guarded(async () => {
    current.body = await answer(current.id, state, isSubgoal);
    current.etag = null;
    render();
  });
}

async function follow(id) {
  following = id;
  const stored = sessionStorage.getItem(MODEL_KEY(id));
  current = { id, body: null, request: stored ? JSON.parse(stored) : null, etag: null };
  stepIndex = 0;
  const drawable = (request) => request && (request.robot.grid || Array.isArray(request.robot.states));
  if (!drawable(current.request)) {
    // A session from another tab or a shared address, or models from
    // another tool: fetch them in a form the drawing reads.
    try {
      current.request = await sessionRequest(id, "tabular");
      sessionStorage.setItem(MODEL_KEY(id), JSON.stringify(current.request));
    } catch (error) {
      if (!(error instanceof ApiError && error.status === 401)) showErrors(error);
    }
  }
  while (following === id) {
    try {
      const { body, etag } = await nextChange(id, current.etag);
      if (following !== id) return;
      if (body) {
        current.body = body;
        current.etag = etag;
        if (!current.questions && (body.status === "awaiting_answer" || body.status === "finished")) {
          const words = await questions(id);
          current.questions = new Map(words.map((w) => [w.state, w]));
        }
        render();
        if (body.status === "finished" || body.status === "failed") {
          // Only answers change it now; they come from this page.
          await new Promise((resolve) => { current.wake = resolve; });
        }
      }
    } catch (error) {
      if (error instanceof ApiError && error.status === 401) {
        pendingAction = () => follow(id);
        show("token-panel", true);
        $("token-input").focus();
      } else {
        showErrors(error);
      }
      return;
    }
  }
}

function route() {
  const match = /^#\/sessions\/([A-Za-z0-9_-]{1,64})$/.exec(location.hash);
  clearErrors();
  if (match) {
    if (following !== match[1]) follow(match[1]);
  } else {
    following = null;
    current = null;
    show("session-panel", false);
    show("start-panel", true);
  }
}

function downloadSvg() {
  const svg = $("drawing").querySelector("svg");
  if (!svg) return;
  const blob = new Blob([new XMLSerializer().serializeToString(svg)], { type: "image/svg+xml" });
  const link = document.createElement("a");
  link.href = URL.createObjectURL(blob);
  link.download = current ? `session-${current.id}.svg` : "model.svg";
  link.click();
  URL.revokeObjectURL(link.href);
}

function setUp() {
  $("start-form").addEventListener("submit", start);
  $("example").addEventListener("change", () => show("file-inputs", $("example").value === "files"));
  $("yes").addEventListener("click", () => reply(current.body.next_query.state, true));
  $("no").addEventListener("click", () => reply(current.body.next_query.state, false));
  $("step-back").addEventListener("click", () => { stepIndex = Math.max(0, stepIndex - 1); render(); });
  $("step-next").addEventListener("click", () => { stepIndex += 1; render(); });
  $("download").addEventListener("click", downloadSvg);
  $("token-form").addEventListener("submit", (event) => {
    event.preventDefault();
    setToken($("token-input").value);
    show("token-panel", false);
    const action = pendingAction;
    pendingAction = null;
    if (action) guarded(action);
  });
  document.addEventListener("keydown", (event) => {
    const query = current?.body?.next_query;
    const typing = ["INPUT", "SELECT", "TEXTAREA"].includes(document.activeElement?.tagName);
    if (!query || typing) return;
    if (event.key === "y") reply(query.state, true);
    if (event.key === "n") reply(query.state, false);
  });
  const zone = document.body;
  zone.addEventListener("dragover", (event) => event.preventDefault());
  zone.addEventListener("drop", async (event) => {
    event.preventDefault();
    await guarded(async () => {
      const files = [...event.dataTransfer.files];
      if (files.length !== 2) throw new Error("drop two files: the robot's model, then the humans'");
      dropped = await Promise.all(files.map(async (f) => parseJson(await f.text(), f.name)));
      $("example").value = "files";
      show("file-inputs", true);
      $("drop-zone").textContent = `Dropped ${files.map((f) => f.name).join(" and ")}.`;
    });
  });
  window.addEventListener("hashchange", route);
  route();
}

setUp();
