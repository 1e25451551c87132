// The participant's page, `#/join/{id}/{join_key}`: for a person who knows
// nothing of the method. The scenario's intro and consent, then one
// question at a time, then the route in words and where to go next. A
// recruitment platform's parameters may come before the `#` or after the
// address (Prolific appends them to the fragment); the participant's id is
// the first of `participant`, `PROLIFIC_PID` and `workerId`. The key of the
// session is kept in this browser for the scenario, so that opening the
// link again comes back to it; elsewhere the same participant id does.
//
// Every word shown here is plain: no term of the method, and the service's
// own error sentences are never shown, only what a person can do.

import { ApiError, NOT_SURE, answer, changeAnswer, join, joinView, nextChange, questions, readSession, sessionRequest, valueOf, withdrawAnswer } from "./api.js";
import { draw, legend, swatch } from "./draw.js";
import { listOf, routeSentence } from "./words.js";
import { $, show } from "./dom.js";

const SAVED = (scenario) => `implicit-goals:joined:${scenario}`;
const ID_PARAMETERS = ["participant", "PROLIFIC_PID", "workerId"];
const SETTLE_MS = 500; // a new question takes no answer sooner
const ANSWER_BUTTONS = ["p-yes", "p-no", "p-not-sure"];
const SAID = new Map([[true, "yes"], [false, "no"], [NOT_SURE, "not sure"]]);
const RETURN = "If you came here from a site such as Prolific, go back to it and follow its instructions for a study you cannot do.";

let current = null; // {scenario, key, participant, parameters, view, session, sessionKey, body, etag, shownAt, robot, changing, undo}
let generation = 0; // bumped when the participant's page is left or opened again

/** The join address's parts: the scenario, its key and the platform's parameters (both sides of the `#`). */
export function joinAddress(hash, search) {
  const match = /^#\/join\/([A-Za-z0-9_-]{1,64})\/([A-Za-z0-9_-]{16,128})(?:[?&](.*))?$/.exec(hash);
  if (!match) return null;
  const parameters = new Map();
  for (const query of [search.replace(/^\?/, ""), match[3] || ""]) {
    for (const [name, value] of new URLSearchParams(query)) {
      if (name && value) parameters.set(name, value);
    }
  }
  const participant = ID_PARAMETERS.map((name) => parameters.get(name)).find((v) => v && v.length <= 128) || null;
  const passed = {};
  for (const [name, value] of parameters) {
    if (ID_PARAMETERS.includes(name) || name.length > 64 || value.length > 256) continue;
    if (Object.keys(passed).length < 64) passed[name] = value;
  }
  return { scenario: match[1], key: match[2], participant, parameters: passed };
}

/** Leaves the participant's page (another address was opened). */
export function leaveParticipant() {
  generation += 1;
  current = null;
  document.body.classList.remove("participant");
  document.title = "implicit-goals";
}

/** One screen of the page: its heading (the study's name unless given) and its sentences; the others hidden. */
function screen(name, title, sentences = []) {
  for (const part of ["p-intro", "p-question", "p-end", "p-notice"]) show(part, part === name);
  show("p-drawing", false);
  $("p-title").textContent = title ?? (current?.view?.name || "A short study");
  if (name === "p-notice") {
    const list = $("p-notice-text");
    list.replaceChildren(...sentences.map((words) => Object.assign(document.createElement("p"), { textContent: words })));
  }
}

function notice(title, ...sentences) {
  screen("p-notice", title, sentences);
  show("p-retry", false);
}

/** What went wrong, in words a participant can act on. */
function trouble(error, retry) {
  if (error instanceof ApiError) {
    if (error.status === 401) return notice("This link does not work", "Please check that you opened the whole link you were given. If you did, it is not valid any more: ask whoever sent it to you for a new one.");
    if (error.status === 403) return notice("This link does not work", "The link you opened cannot be used for this. Please ask whoever sent it to you for a new one.");
    if (error.status === 404) return notice("This study is over", "There is nothing to answer here any more. Thank you for your interest.", RETURN);
    if (error.status === 409 && /scenario-full/.test(error.type || "")) return notice("This study is full", "It has all the answers it needs. Thank you for your interest.", RETURN);
    if (error.status === 409 && /scenario-closed/.test(error.type || "")) return notice("This study is closed", "It takes no more answers. Thank you for your interest.", RETURN);
    if (error.status === 409) return notice("Something went wrong", "This study cannot go on right now. Please let whoever sent you the link know.");
    if (error.status === 429) {
      notice("Many people are starting at once", "Please wait a moment, then try again.");
      show("p-retry", true);
      $("p-retry").onclick = retry;
      return undefined;
    }
  }
  notice("Something went wrong", "The page could not reach the study. Please check your connection, then try again.");
  show("p-retry", true);
  $("p-retry").onclick = retry;
  return undefined;
}

function saved(scenario) {
  try {
    return JSON.parse(localStorage.getItem(SAVED(scenario)) || "null");
  } catch {
    return null;
  }
}

function save(scenario, session, key, participant) {
  try {
    localStorage.setItem(SAVED(scenario), JSON.stringify({ session, key, participant }));
  } catch { /* private mode: the link starts afresh when opened again */ }
}

/** Opens the participant's page for the join address `address` (see `joinAddress`). */
export async function openParticipant(address) {
  const mine = ++generation;
  document.body.classList.add("participant");
  current = { ...address, view: null, session: null, sessionKey: null, body: null, etag: null, shownAt: 0, robot: null };
  screen("p-notice", "Opening the study\u2026", []);
  show("p-retry", false);
  try {
    const view = await joinView(address.scenario, address.key);
    if (mine !== generation) return;
    current.view = view;
    document.title = view.name || "A short study";
    // This browser's session of the scenario, for the same person.
    const before = saved(address.scenario);
    if (before && (before.participant ?? null) === address.participant && await resume(mine, before)) return;
    if (mine !== generation) return;
    if (view.status === "failed") return notice("Something went wrong", "This study cannot go on right now. Please let whoever sent you the link know.");
    if (!view.accepting && !address.participant) return notice("This study is closed", "It takes no more answers. Thank you for your interest.", RETURN);
    // Closed or full: a participant who joined before still comes back, and
    // anyone else is told so before any intro.
    if (!view.accepting) return await begin(mine, false);
    if (view.intro || view.consent) return introduce(mine, view);
    await begin(mine, false);
  } catch (error) {
    if (mine === generation) trouble(error, () => openParticipant(address));
  }
}

/** Comes back to a session this browser joined; whether it could. */
async function resume(mine, before) {
  try {
    const { body, etag } = await readSession(before.session, before.key);
    if (mine !== generation) return true;
    Object.assign(current, { session: before.session, sessionKey: before.key, body, etag });
    await follow(mine);
    return true;
  } catch (error) {
    if (error instanceof ApiError && [401, 403, 404].includes(error.status)) return false;
    throw error;
  }
}

function introduce(mine, view) {
  screen("p-intro", null);
  $("p-intro-text").textContent = view.intro || "";
  show("p-intro-text", Boolean(view.intro));
  show("p-consent", Boolean(view.consent));
  $("p-consent-text").textContent = view.consent || "";
  $("p-agree").checked = false;
  $("p-start").disabled = Boolean(view.consent);
  $("p-agree").onchange = () => { $("p-start").disabled = !$("p-agree").checked; };
  $("p-start").onclick = async () => {
    $("p-start").disabled = true;
    try {
      await begin(mine, Boolean(view.consent));
    } catch (error) {
      if (mine === generation) trouble(error, () => openParticipant(current));
    }
  };
  $(view.consent ? "p-agree" : "p-start").focus();
}

/** Joins (or, with the same participant id, comes back) and follows the session. */
async function begin(mine, consent) {
  const fields = {};
  if (current.participant) fields.participant = current.participant;
  if (Object.keys(current.parameters).length) fields.parameters = current.parameters;
  if (consent) fields.consent = true;
  screen("p-notice", null, ["Getting your first question ready\u2026"]);
  const body = await join(current.scenario, current.key, fields);
  if (mine !== generation) return;
  Object.assign(current, { session: body.id, sessionKey: body.session_key, body, etag: null });
  save(current.scenario, body.id, body.session_key, current.participant);
  await follow(mine);
}

/** Shows the session as it is, and waits for it while it is being prepared. */
async function follow(mine) {
  for (;;) {
    if (mine !== generation) return;
    const body = current.body;
    if (body.status !== "queued" && body.status !== "computing") {
      await fetchTask(mine);
      if (mine === generation) render();
      return;
    }
    screen("p-notice", null, ["Getting your first question ready\u2026"]);
    const next = await nextChange(current.session, current.etag, current.sessionKey);
    if (next.body) Object.assign(current, { body: next.body, etag: next.etag });
  }
}

/** The task to draw, when the scenario shows it (without it, words only). */
async function fetchTask(mine) {
  if (!current.body.show_drawing || current.robot) return;
  try {
    const { robot } = await sessionRequest(current.session, "tabular", current.sessionKey);
    if (mine === generation) current.robot = robot;
  } catch { /* the questions do not need it */ }
}

/** What each mark on the drawing means, in a participant's words. */
const MARKS = {
  asked: "the place this question is about",
  candidate: "a place you may be asked about",
  yes: "you said yes: the route must pass it",
  no: "you said no",
  route: "the route",
  edge: "a way from one place to another, with its chance in brackets when it is not certain",
  "dead-end": "\u201c(dead end)\u201d after a name: there is no way on from there",
  door: "a one-way door: every move on it goes the way the wedge points",
  wall: "a wall",
  puddle: "a puddle: moves slip more often there",
};

/** Draws the task under the question or the route (`ended`), the whole of it in the width of the screen. */
function showTask(body, ended) {
  const robot = current.robot;
  const answers = new Map((body.answers || []).map((a) => [a.state, valueOf(a)]));
  const outcome = body.outcome;
  const route = ended ? (outcome?.kind === "achievable" ? outcome : outcome?.best_effort)?.route : null;
  const view = {
    candidates: new Set(ended ? [] : (body.candidates || []).map((c) => c.state)),
    unachievable: new Set(),
    answers,
    asked: ended ? null : body.next_query?.state ?? null,
    route: Array.isArray(route) ? route.map((r) => r.state) : null,
    rules: [],
    onChoose: null,
  };
  const drawn = robot ? draw(robot, view) : null;
  if (!drawn) return;
  const svg = drawn.svg;
  for (const name of ["width", "height"]) svg.removeAttribute(name);
  svg.setAttribute("aria-label", "A map of the places on the way");
  svg.querySelector("title").textContent = "A map of the places on the way";
  $("p-map").replaceChildren(svg);
  const items = legend(robot, view).filter(([kind]) => MARKS[kind]).map(([kind]) => {
    const item = document.createElement("li");
    item.append(swatch(kind, Boolean(robot.grid)), document.createTextNode(MARKS[kind]));
    return item;
  });
  $("p-legend").replaceChildren(...items);
  show("p-drawing", true);
}

/** "Question 2, about 1 more to go". */
function progressWords(query) {
  const number = query.asked_so_far + 1;
  const more = Math.max(0, Math.round(query.expected_remaining_cost - 1));
  if (current.body.options?.cost != null && current.body.options.cost !== 1) return `Question ${number}`;
  if (more === 0) return `Question ${number}, probably the last`;
  return `Question ${number}, about ${more} more to go`;
}

function render() {
  const body = current.body;
  const asking = current.changing || (body.status === "awaiting_answer" ? body.next_query : null);
  if (asking) {
    screen("p-question", null);
    $("p-progress").textContent = current.changing
      ? `Change your answer (you said ${SAID.get(current.changing.before)})`
      : progressWords(asking);
    show("p-keep-line", Boolean(current.changing));
    $("p-question-text").textContent = asking.question;
    $("p-why").textContent = asking.explanation;
    show("p-undo-line", Boolean(current.undo) && !current.changing);
    showTask(body, false);
    current.shownAt = performance.now();
    // A second tap meant for the question just answered must not answer
    // this one, which appears under the same finger: the buttons wait.
    for (const button of ANSWER_BUTTONS) $(button).disabled = true;
    const shown = current.shownAt;
    setTimeout(() => {
      if (current?.shownAt !== shown) return;
      for (const button of ANSWER_BUTTONS) $(button).disabled = false;
    }, SETTLE_MS);
    return;
  }
  if (body.status === "finished") return finish(body);
  if (body.status === "abandoned") return notice("This link has expired", "Too much time passed since the last answer, so this study cannot go on here. Thank you for your time.", RETURN);
  return notice("Something went wrong", "This study cannot go on right now. Please let whoever sent you the link know.");
}

/** The end: thanks, the route in words, and where to go next. */
function finish(body) {
  screen("p-end", null);
  const outcome = body.outcome;
  const route = outcome?.kind === "achievable" ? outcome : outcome?.best_effort;
  // The places in order; how likely and how long are for the researcher.
  const said = route?.route ? routeSentence({ route: route.route }) : null;
  const words = [];
  if (outcome?.kind === "infeasible") {
    words.push("The places you said yes to cannot all be passed on one route, so the route keeps as many of them as it can.");
    const label = (state) => (body.candidates || []).find((c) => c.state === state)?.label ?? state;
    const kept = new Set(route?.subgoals || []);
    const left = (outcome.confirmed || []).filter((state) => !kept.has(state)).map(label);
    if (left.length) words.push(`It leaves out ${listOf(left)}.`);
  }
  const unsure = outcome?.kind === "achievable" ? outcome.left_out || [] : [];
  if (unsure.length) {
    const label = (state) => (body.candidates || []).find((c) => c.state === state)?.label ?? state;
    words.push(`It does not pass ${listOf(unsure.map(label))}, which you were not sure about: no route passes ${unsure.length === 1 ? "it" : "them"} together with the places it does pass.`);
  }
  if (said) words.push(said);
  $("p-route").textContent = words.join(" ");
  show("p-route", words.length > 0);
  const completion = body.completion;
  show("p-code-line", Boolean(completion?.code));
  $("p-code").textContent = completion?.code || "";
  show("p-done", Boolean(completion?.url));
  if (completion?.url) $("p-done").href = completion.url;
  show("p-close", !completion?.url);
  showAnswers(body);
  showTask(body, true);
  $("p-end-title").focus();
}

/** The answers given, each with Change, and Undo for the last. */
function showAnswers(body) {
  const label = (state) => (body.candidates || []).find((c) => c.state === state)?.label ?? state;
  const items = (body.answers || []).map((a) => {
    const item = document.createElement("li");
    item.append(document.createTextNode(`${label(a.state)}: ${SAID.get(valueOf(a))} `));
    const change = document.createElement("button");
    change.type = "button";
    change.textContent = "Change";
    change.setAttribute("aria-label", `Change your answer about ${label(a.state)}`);
    change.addEventListener("click", () => askAgain(a.state));
    item.appendChild(change);
    return item;
  });
  $("p-answers").replaceChildren(...items);
  show("p-answers-part", items.length > 0);
  show("p-end-undo-line", Boolean(current.undo));
}

/** Asks the question about `state` again, for a new answer. */
async function askAgain(state) {
  const mine = generation;
  try {
    const words = (await questions(current.session, current.sessionKey)).find((q) => q.state === state);
    if (mine !== generation || !words) return;
    const before = (current.body.answers || []).find((a) => a.state === state);
    current.changing = { state, before: before ? valueOf(before) : undefined, question: words.question, explanation: words.explanation };
    render();
    $("p-question-text").focus();
  } catch (error) {
    if (mine !== generation) return;
    trouble(error, () => askAgain(state));
  }
}

/** Takes back the last answer or change: the answer before it again, or none. */
async function undo() {
  const last = current?.undo;
  if (!last) return;
  const mine = generation;
  current.undo = null;
  try {
    const key = { key: current.sessionKey };
    const after = last.before === undefined
      ? await withdrawAnswer(current.session, last.state, key)
      : await changeAnswer(current.session, last.state, last.before, key);
    if (mine !== generation) return;
    current.body = after;
    render();
    $("p-question-text").focus();
  } catch (error) {
    if (mine !== generation) return;
    current.undo = last;
    trouble(error, () => { render(); undo(); });
  }
}

async function reply(value) {
  const body = current?.body;
  const changing = current?.changing;
  const query = changing || body?.next_query;
  if (!query || (!changing && body.status !== "awaiting_answer") || $("p-yes").disabled) return;
  for (const button of ANSWER_BUTTONS) $(button).disabled = true;
  const mine = generation;
  const responseMs = Math.round(performance.now() - current.shownAt);
  const before = (body.answers || []).find((a) => a.state === query.state);
  try {
    const options = { key: current.sessionKey, responseMs };
    const after = before
      ? await changeAnswer(current.session, query.state, value, options)
      : await answer(current.session, query.state, value, options);
    if (mine !== generation) return;
    current.body = after;
    current.changing = null;
    current.undo = { state: query.state, before: before ? valueOf(before) : undefined };
    render();
    if (after.next_query) $("p-question-text").focus();
  } catch (error) {
    if (mine !== generation) return;
    if (error instanceof ApiError && error.status === 409) {
      // Answered meanwhile (another tab): show the session as it is now.
      const { body: now, etag } = await readSession(current.session, current.sessionKey);
      Object.assign(current, { body: now, etag });
      render();
      return;
    }
    // Try again sends the same answer, measured as before.
    trouble(error, () => {
      render();
      current.shownAt -= responseMs;
      for (const button of ANSWER_BUTTONS) $(button).disabled = false;
      reply(value);
    });
  }
}

/** Wires the participant's controls once. */
export function setUpParticipant() {
  $("p-yes").addEventListener("click", () => reply(true));
  $("p-no").addEventListener("click", () => reply(false));
  $("p-not-sure").addEventListener("click", () => reply(NOT_SURE));
  $("p-undo").addEventListener("click", undo);
  $("p-end-undo").addEventListener("click", undo);
  $("p-keep").addEventListener("click", () => {
    if (!current?.changing) return;
    current.changing = null;
    render();
  });
  document.addEventListener("keydown", (event) => {
    if (!current || $("p-question").hidden || event.ctrlKey || event.metaKey || event.altKey) return;
    if (event.key === "y") reply(true);
    if (event.key === "n") reply(false);
    if (event.key === "s") reply(NOT_SURE);
  });
}
