// The page: pick or load models, start a session (or a scenario for many
// people), follow it, answer, see the outcome in words and the route on
// the drawing. Routes: `#/` (start), `#/sessions/{id}` (a session; its
// models are kept for this tab so a reload draws it again),
// `#/scenarios/{id}` (a scenario and its answers so far) and
// `#/scenarios/{id}/new` (starts a session of it and shows that session),
// and `#/join/{id}/{join_key}` (the participant's page: participant.js).
import { ApiError, NOT_SURE, answer, changeAnswer, joinScenario, nextChange, questions, readSession, sessionRequest, setToken, valueOf, withdrawAnswer } from "./api.js";
import { Frame } from "./frame.js";
import { short } from "./words.js";
import { SCENARIO_MODEL_KEY, closeShown, copyShare, download, followScenario, leaveScenario, render as renderScenario, scenarioShown } from "./scenario.js";
import { joinAddress, leaveParticipant, openParticipant, setUpParticipant } from "./participant.js";
import { $, show } from "./dom.js";
import { MODEL_KEY, page, store } from "./state.js";
import { FIELDS, clearErrors, guarded, setFieldError, showErrors } from "./form_errors.js";
import { labelOf, renderOutcome, sessionStatus, shownPolicy, showDrawing, stages } from "./session_view.js";
import { renderAudience, renderStart, start, takeDropped } from "./start.js";

// ------------------------------------------------------------ the session view

/** Forgets everything shown of a session: its outcome, stages, route, questions and any open choice. */
function resetSession() {
  closeChoice();
  page.stepIndex = 0;
  for (const id of ["question-panel", "outcome-panel", "policy-steps", "steps", "candidates-none", "download", "undo-line"]) show(id, false);
  for (const id of ["question", "explanation", "remaining", "outcome", "outcome-detail", "outcome-value", "step-label", "status"]) $(id).textContent = "";
  $("candidates").replaceChildren();
  $("legend").replaceChildren();
  page.sessionFrame?.showElement(document.createElement("div"));
}

/** Shows the session followed: its status, the open question, the outcome with its stages, the candidates and the drawing. */
function render() {
  if (!page.current) return;
  const { body, request } = page.current;
  show("start-panel", false);
  show("session-panel", true);
  $("status").textContent = sessionStatus(body);
  if (!body) return;
  const query = body.next_query;
  renderQuestion(query, body, request);
  const { rules, route } = renderStages(body);
  if (page.choosing && !answerable(body)) closeChoice();
  renderCandidates(body, query);
  const view = {
    candidates: new Set((body.candidates || []).map((c) => c.state)),
    unachievable: new Set(body.unachievable || []),
    answers: answersOf(body),
    asked: query ? query.state : null,
    route,
    rules,
    onChoose: body.status === "awaiting_answer" ? openChoice : null,
  };
  // A new view for the outcome: the whole model, so the whole route shows.
  const outcome = Boolean(body.outcome);
  const drawn = showDrawing(page.sessionFrame, $("legend"), request?.robot || null, view, `${page.current.id}:${outcome ? "outcome" : "questions"}`, null, "", outcome);
  show("download", drawn);
  // The stages of the policy are shown on the drawing; without one, only the route is listed.
  if (!drawn) show("policy-steps", false);
}

/** The session's answers: Map state -> true, false or NOT_SURE. */
function answersOf(body) {
  return new Map((body.answers || []).map((a) => [a.state, valueOf(a)]));
}

/** Whether a session takes answers and changes to them: awaiting one, or finished (a change may reopen it). */
const answerable = (body) => body?.status === "awaiting_answer" || body?.status === "finished";

/** What the person said, in words. */
function said(value) {
  if (value === NOT_SURE) return "you said not sure";
  return value ? "you said yes" : "you said no";
}

/** The open question, its reason, and how many more are expected (or what they cost). */
function renderQuestion(query, body, request) {
  show("question-panel", Boolean(query));
  if (!query) return;
  const current = page.current;
  if (current.shown?.state !== query.state) current.shown = { state: query.state, at: performance.now() };
  $("question").textContent = query.question;
  $("explanation").textContent = query.explanation;
  const cost = request?.options?.cost;
  const remaining = short(query.expected_remaining_cost);
  // Answers given count, whether asked or volunteered.
  const given = (body.answers || []).length;
  const so = `${given} ${given === 1 ? "answer" : "answers"} so far`;
  $("remaining").textContent = cost == null || cost === 1
    ? `About ${remaining} more ${Number(remaining) === 1 ? "question" : "questions"} expected (${so}).`
    : `Expected cost of the questions still to come: ${remaining}, at ${short(cost)} a question (${so}).`;
}

/** The outcome and the stage of its policy shown: {rules of that stage, route as state ids or null}. */
function renderStages(body) {
  const outcome = body.outcome;
  show("outcome-panel", Boolean(outcome));
  // The stages of a policy belong to a finished session only.
  show("policy-steps", false);
  if (!outcome) return { rules: [], route: null };
  renderOutcome(body);
  const policy = shownPolicy(outcome);
  const route = Array.isArray(policy?.route) ? policy.route.map((r) => r.state) : null;
  const all = stages(policy);
  page.stepIndex = Math.min(page.stepIndex, Math.max(0, all.length - 1));
  show("policy-steps", all.length > 0);
  show("steps", all.length > 1);
  if (!all.length) return { rules: [], route };
  $("step-label").textContent = all.length > 1
    ? `Stage ${page.stepIndex + 1} of ${all.length}: ${all[page.stepIndex].words}.`
    : "";
  $("step-back").disabled = page.stepIndex === 0;
  $("step-next").disabled = page.stepIndex >= all.length - 1;
  return { rules: all[page.stepIndex].rules, route };
}

/** The list of candidates, each with what is known of it, Yes and No while it may be answered, and why it is one. */
function renderCandidates(body, query) {
  // A session that failed or is still computing has no candidates to speak of.
  show("candidates-part", Array.isArray(body.candidates));
  const finished = body.status === "finished";
  const what = "In at least one way you might see the task, every route to the goal passes each of them, so you might take it for granted.";
  $("candidates-hint").textContent = finished
    ? "The session is finished; these are the places that were candidates. Change gives an answer again: the session goes on from the answers as they are then, and may ask more."
    : `${what} While questions remain, you may answer about any of them, here or on the drawing.`;
  const kept = new Set(finished ? shownPolicy(body.outcome)?.subgoals || [] : []);
  const unachievable = new Set(body.unachievable || []);
  const answers = answersOf(body);
  show("candidates-none", (body.candidates || []).length === 0 && body.status !== "queued" && body.status !== "computing");
  const notesOf = (c) => {
    const notes = [];
    if (unachievable.has(c.state)) notes.push("no route of the robot can pass it");
    if (answers.has(c.state)) notes.push(said(answers.get(c.state)));
    if (finished && (body.outcome.left_out || []).includes(c.state)) notes.push("left out: no route passes it together with the places the route keeps");
    if (query && query.state === c.state) notes.push("asked now");
    if (finished && !answers.has(c.state)) notes.push(!kept.has(c.state) ? "not asked"
      : body.candidates.length === 1 ? "not asked: kept, since the route can pass it" : "not asked: kept, since it could be had together with the rest");
    return notes;
  };
  const open = (c) => body.status === "awaiting_answer" && !answers.has(c.state);
  const changeable = (c) => answerable(body) && answers.has(c.state);
  $("candidates").replaceChildren(...(body.candidates || []).map((c) => candidateItem(c, notesOf(c), open(c), changeable(c))));
}

/** One candidate of the list: its name, its notes, Yes, No and Not sure when `open`, Change when `changeable`, and why it is one. */
function candidateItem(c, notes, open, changeable) {
  const item = document.createElement("li");
  const name = document.createElement("span");
  name.textContent = c.label;
  item.appendChild(name);
  if (notes.length) {
    const note = document.createElement("span");
    note.className = "note";
    note.textContent = `(${notes.join("; ")})`;
    item.appendChild(note);
  }
  const buttons = document.createElement("span");
  buttons.className = "buttons";
  const button = (word, label, action) => {
    const b = document.createElement("button");
    b.type = "button";
    b.textContent = word;
    b.setAttribute("aria-label", label);
    b.addEventListener("click", action);
    buttons.appendChild(b);
  };
  if (open) {
    for (const [word, value] of [["Yes", true], ["No", false], ["Not sure", NOT_SURE]]) {
      button(word, `${word} to ${c.label}`, () => reply(c.state, value));
    }
  }
  if (changeable) button("Change", `Change your answer about ${c.label}`, () => openChoice(c.state));
  if (buttons.childElementCount) item.appendChild(buttons);
  const words = page.current.questions?.get(c.state);
  if (words) {
    const why = document.createElement("span");
    why.className = "why";
    why.textContent = words.explanation;
    item.appendChild(why);
  }
  return item;
}

// ------------------------------------------------------------ answering

/** A candidate chosen on the drawing, or its answer to change: Yes, No, Not sure, Take back or Cancel, in the page. */
function openChoice(state) {
  const dialog = $("choice");
  const words = page.current?.questions?.get(state);
  const label = labelOf(state);
  const before = answersOf(page.current?.body || {}).get(state);
  page.choosing = state;
  $("choice-question").textContent = words?.question || `Do you want the route to pass through ${label}?`;
  $("choice-before").textContent = before === undefined ? "" : `Before, ${said(before)}.`;
  show("choice-before", before !== undefined);
  $("choice-explanation").textContent = words?.explanation || "";
  show("choice-withdraw", before !== undefined);
  markChosen(state);
  if (!dialog.open) dialog.showModal();
  $("choice-cancel").focus();
  // The place chosen stays in view above the dialog, which opens low.
  const ring = $("drawing").querySelector("[data-chosen]");
  const room = dialog.getBoundingClientRect().top;
  const box = ring?.getBoundingClientRect();
  if (box && box.bottom > room - 8) window.scrollBy({ top: box.bottom - room + 24 });
}

function closeChoice() {
  page.choosing = null;
  markChosen(null);
  const dialog = $("choice");
  if (dialog.open) dialog.close();
}

/** Rings the place chosen on the drawing (and fades the open question's ring) while its dialog is open. */
function markChosen(state) {
  const svg = $("drawing").querySelector("svg");
  if (!svg) return;
  for (const node of svg.querySelectorAll("[data-chosen]")) node.removeAttribute("data-chosen");
  svg.classList.toggle("page.choosing", state != null);
  if (state == null) return;
  const group = [...svg.querySelectorAll("[data-candidate]")].find((g) => g.getAttribute("data-candidate") === state);
  group?.querySelector("[data-mark=candidate]")?.setAttribute("data-chosen", "");
}

function chosen(value) {
  const state = page.choosing;
  closeChoice();
  if (state != null) reply(state, value);
}

/** Takes back the answer about the candidate whose dialog is open. */
function takeBack() {
  const state = page.choosing;
  closeChoice();
  if (state != null) applyChange(state, undefined);
}

/** Answers about `state` (`value`: true, false or NOT_SURE), or changes the answer it has. */
async function reply(state, value) {
  if (!page.current) return;
  const before = answersOf(page.current.body).get(state);
  if (before !== undefined) return applyChange(state, value);
  await guarded(async () => {
    // The time to answer the question shown; none for a place chosen unasked.
    const shown = page.current.shown?.state === state ? page.current.shown : null;
    const responseMs = shown ? Math.round(performance.now() - shown.at) : null;
    page.current.body = await answer(page.current.id, state, value, { responseMs });
    offerUndo(state, before, value);
    render();
    // Where the answer came from may be gone: keyboard focus goes on to
    // the next question, or to the outcome.
    const lost = !document.activeElement || document.activeElement === document.body;
    if (lost) (page.current.body.next_query ? $("yes") : $("outcome")).focus();
  });
}

/** Sets the answer about `state` to `value` (undefined: takes it back), offering to undo it. */
async function applyChange(state, value) {
  const current = page.current;
  if (!current) return;
  const before = answersOf(current.body).get(state);
  await guarded(async () => {
    current.body = value === undefined
      ? await withdrawAnswer(current.id, state)
      : await changeAnswer(current.id, state, value);
    offerUndo(state, before, value);
    render();
  });
}

/** The line that offers to undo the answer just given about `state`, which was `before`. */
function offerUndo(state, before, value) {
  page.current.undo = { state, before };
  const label = labelOf(state);
  const answer = value === NOT_SURE ? "not sure" : value ? "yes" : "no";
  let words = `${said(value).replace(/^you/, "You")} about ${label}.`;
  if (value === undefined) words = `You took back your answer about ${label}.`;
  else if (before !== undefined) words = `You changed your answer about ${label} to ${answer}.`;
  $("undo-text").textContent = words;
  show("undo-line", true);
}

/** Undoes the last answer or change: the answer before it again, or none. */
async function undo() {
  const last = page.current?.undo;
  if (!last) return;
  show("undo-line", false);
  page.current.undo = null;
  await guarded(async () => {
    page.current.body = last.before === undefined
      ? await withdrawAnswer(page.current.id, last.state)
      : await changeAnswer(page.current.id, last.state, last.before);
    render();
    $("status").focus?.();
  });
}

// ------------------------------------------------------------ following a session

const drawable = (request) => Boolean(request?.robot && (request.robot.grid || Array.isArray(request.robot.states)));

async function loadQuestions(id) {
  const words = await questions(id);
  if (page.current?.id === id) page.current.questions = new Map(words.map((w) => [w.state, w]));
}

async function follow(id) {
  page.following = id;
  resetSession();
  const stored = sessionStorage.getItem(MODEL_KEY(id));
  page.current = { id, body: null, request: stored ? JSON.parse(stored) : null, etag: null, questions: null };
  render();
  // A session from another tab or a shared address, or models from
  // another tool: fetch them in a form the drawing reads, while the
  // session itself is read.
  const models = drawable(page.current.request) ? null : sessionRequest(id, "tabular").then((request) => {
    if (page.current?.id !== id) return;
    page.current.request = request;
    store(MODEL_KEY(id), JSON.stringify(request));
  }).catch((error) => {
    // A session that is not there is said once, by the read below.
    if (!(error instanceof ApiError && (error.status === 401 || error.status === 404))) showErrors(error);
  });
  let first = true;
  let failures = 0;
  while (page.following === id) {
    try {
      // The first read is never held: it shows the session as it is now.
      const { body, etag } = first ? await readSession(id) : await nextChange(id, page.current.etag);
      first = false;
      failures = 0;
      if (page.following !== id) return;
      if (body) {
        page.current.body = body;
        page.current.etag = etag;
        const work = [];
        if (models) work.push(models);
        if (!page.current.questions && (body.status === "awaiting_answer" || body.status === "finished")) work.push(loadQuestions(id).catch(() => {}));
        await Promise.all(work);
        if (page.following !== id) return;
        render();
        // Only this page's answers change a finished session now.
        if (body.status === "finished" || body.status === "failed") return;
      }
    } catch (error) {
      if (error instanceof ApiError) {
        if (error.status === 404) {
          if (page.following === id) showMissing(`There is no session ${id}: it may have expired or been deleted.`);
        } else if (error.status === 401) {
          page.pendingAction = () => follow(id);
          show("token-panel", true);
          $("token-input").focus();
        } else {
          showErrors(error);
        }
        return;
      }
      // The connection dropped: try again, a little later each time.
      failures += 1;
      $("status").textContent = "The connection to the service was lost; trying again\u2026";
      await new Promise((resolve) => setTimeout(resolve, Math.min(10000, 500 * 2 ** failures)));
      first = true;
    }
  }
}

/** Says why an address shows no session, with nothing else of the session view. */
function showMissing(words) {
  page.following = null;
  page.current = null;
  leaveScenario();
  resetSession();
  clearErrors();
  show("session-panel", false);
  show("start-panel", false);
  show("scenario-panel", false);
  $("missing-text").textContent = words;
  show("missing-panel", true);
}

/** A join address that is not one: said in plain words, on the participant's page. */
function showMissingParticipant() {
  for (const part of ["p-intro", "p-question", "p-end"]) show(part, false);
  show("p-notice", true);
  show("p-retry", false);
  $("p-title").textContent = "This link does not work";
  const words = document.createElement("p");
  words.textContent = "The link you opened is not complete. Please copy the whole link again, or ask whoever sent it to you for a new one.";
  $("p-notice-text").replaceChildren(words);
}

/** Starts a session of scenario `id` and shows it, in place of the `/new` address. */
async function join(id) {
  if (page.joining === id) return;
  page.joining = id;
  page.following = null;
  page.current = null;
  resetSession();
  show("start-panel", false);
  show("session-panel", true);
  $("status").textContent = "Starting a session of this scenario for you\u2026";
  const address = location.hash;
  await guarded(async () => {
    let body;
    try {
      body = await joinScenario(id);
    } catch (error) {
      if (error instanceof ApiError && error.status === 404) {
        showMissing(`There is no scenario ${id}: it may have expired or been deleted.`);
        return;
      }
      throw error;
    }
    const models = sessionStorage.getItem(SCENARIO_MODEL_KEY(id));
    if (models) store(MODEL_KEY(body.id), models);
    if (location.hash !== address) return; // gone elsewhere meanwhile
    // The session's own address replaces this one: a reload or Back never starts another.
    history.replaceState(null, "", `#/sessions/${body.id}`);
    route();
  });
  page.joining = null;
}

function route() {
  document.body.classList.remove("booting");
  const link = joinAddress(location.hash, location.search);
  if (link || /^#\/join(\/|$)/.test(location.hash)) {
    page.following = null;
    page.current = null;
    leaveScenario();
    resetSession();
    clearErrors();
    closeChoice();
    for (const panel of ["start-panel", "session-panel", "scenario-panel", "missing-panel", "token-panel"]) show(panel, false);
    show("participant-panel", true);
    if (link) openParticipant(link);
    else {
      leaveParticipant();
      document.body.classList.add("participant");
      showMissingParticipant();
    }
    return;
  }
  leaveParticipant();
  show("participant-panel", false);
  const match = /^#\/sessions\/([A-Za-z0-9_-]{1,64})$/.exec(location.hash);
  const scenario = /^#\/scenarios\/([A-Za-z0-9_-]{1,64})(\/new)?$/.exec(location.hash);
  clearErrors();
  closeChoice();
  show("missing-panel", false);
  if (!scenario) {
    leaveScenario();
    show("scenario-panel", false);
  }
  if (scenario) {
    page.following = null;
    page.current = null;
    resetSession();
    show("start-panel", false);
    if (scenario[2]) {
      leaveScenario();
      show("scenario-panel", false);
      join(scenario[1]);
    } else {
      show("session-panel", false);
      if (scenarioShown() !== scenario[1]) followScenario(scenario[1], scenarioHooks);
    }
  } else if (/^#\/scenarios(\/|$)/.test(location.hash)) {
    showMissing(`The address ${location.hash} is not a scenario address: it is #/scenarios/ and a scenario id of 1 to 64 letters, digits, \u201c-\u201d or \u201c_\u201d, then /new to start a session of it.`);
  } else if (!match && /^#\/sessions(\/|$)/.test(location.hash)) {
    let typed = location.hash.slice("#/sessions/".length);
    try { typed = decodeURIComponent(typed); } catch { /* shown as typed */ }
    showMissing(`The address ${location.hash} is not a session address: a session id is 1 to 64 letters, digits, \u201c-\u201d or \u201c_\u201d${typed ? `, and \u201c${typed}\u201d is not one` : ""}.`);
  } else if (match) {
    if (page.following !== match[1]) follow(match[1]);
  } else {
    page.following = null;
    page.current = null;
    resetSession();
    show("session-panel", false);
    show("start-panel", true);
    renderStart();
  }
}

function downloadSvg() {
  // The legend the page shows beside the drawing goes into the file.
  const legend = [...$("legend").querySelectorAll(".legend li")].map((item) => [item.querySelector("svg"), item.textContent]);
  const svg = page.sessionFrame.standalone(legend);
  if (!svg) return;
  const blob = new Blob([svg], { type: "image/svg+xml" });
  const link = document.createElement("a");
  link.href = URL.createObjectURL(blob);
  link.download = page.current ? `session-${page.current.id}.svg` : "model.svg";
  link.click();
  URL.revokeObjectURL(link.href);
}

const scenarioHooks = {
  showDrawing: (...args) => showDrawing(...args),
  get frame() { return page.scenarioFrame; },
  showErrors,
  showMissing,
  askToken(retry) {
    page.pendingAction = retry;
    show("token-panel", true);
    $("token-input").focus();
  },
};

/**
 * After a step, the stage's drawing in view: with the stage buttons below
 * it where both fit on the screen, else the drawing's top at the screen's.
 */
function showStage() {
  const drawing = $("drawing").getBoundingClientRect();
  const steps = $("steps").getBoundingClientRect();
  if (steps.bottom - drawing.top <= innerHeight) $("steps").scrollIntoView({ block: "end" });
  else $("drawing").scrollIntoView({ block: "start" });
}

function setUp() {
  page.startFrame = new Frame($("start-drawing"));
  page.sessionFrame = new Frame($("drawing"));
  page.scenarioFrame = new Frame($("scenario-drawing"));
  $("start-form").addEventListener("submit", start);
  for (const control of ["audience-me", "audience-many", "learn"]) $(control).addEventListener("change", renderAudience);
  renderAudience();
  $("share-copy").addEventListener("click", copyShare);
  $("share-close").addEventListener("click", () => guarded(closeShown));
  $("download-ndjson").addEventListener("click", () => guarded(() => download(false)));
  $("download-csv").addEventListener("click", () => guarded(() => download(true)));
  $("download-answers").addEventListener("click", () => guarded(() => download(true, "answers")));
  $("scenario-new").addEventListener("click", () => { location.hash = "#/"; });
  let resizing = null;
  window.addEventListener("resize", () => {
    clearTimeout(resizing);
    resizing = setTimeout(() => { if (!$("scenario-panel").hidden) renderScenario(); }, 150);
  });
  $("example").addEventListener("change", renderStart);
  const dropHint = $("drop-zone").textContent;
  for (const input of ["robot-file", "humans-file"]) {
    $(input).addEventListener("change", () => { $("drop-zone").textContent = dropHint; clearErrors(); renderStart(); });
  }
  for (const field of Object.keys(FIELDS)) $(field).addEventListener("input", () => setFieldError(field, null));
  $("yes").addEventListener("click", () => reply(page.current.body.next_query.state, true));
  $("no").addEventListener("click", () => reply(page.current.body.next_query.state, false));
  $("not-sure").addEventListener("click", () => reply(page.current.body.next_query.state, NOT_SURE));
  $("undo").addEventListener("click", undo);
  $("choice-yes").addEventListener("click", () => chosen(true));
  $("choice-no").addEventListener("click", () => chosen(false));
  $("choice-not-sure").addEventListener("click", () => chosen(NOT_SURE));
  $("choice-withdraw").addEventListener("click", takeBack);
  $("choice-cancel").addEventListener("click", closeChoice);
  $("choice").addEventListener("close", () => { page.choosing = null; });
  $("new-session").addEventListener("click", () => { location.hash = "#/"; });
  $("missing-new").addEventListener("click", () => { location.hash = "#/"; });
  $("step-back").addEventListener("click", () => { page.stepIndex = Math.max(0, page.stepIndex - 1); render(); showStage(); });
  $("step-next").addEventListener("click", () => { page.stepIndex += 1; render(); showStage(); });
  $("download").addEventListener("click", downloadSvg);
  $("token-form").addEventListener("submit", (event) => {
    event.preventDefault();
    setToken($("token-input").value);
    show("token-panel", false);
    const action = page.pendingAction;
    page.pendingAction = null;
    if (action) guarded(action);
  });
  document.addEventListener("keydown", (event) => {
    if (event.ctrlKey || event.metaKey || event.altKey) return;
    if ($("choice").open) {
      if (event.key === "y") { event.preventDefault(); chosen(true); }
      if (event.key === "n") { event.preventDefault(); chosen(false); }
      if (event.key === "s") { event.preventDefault(); chosen(NOT_SURE); }
      return;
    }
    const query = page.current?.body?.next_query;
    const typing = ["INPUT", "SELECT", "TEXTAREA"].includes(document.activeElement?.tagName);
    if (!query || typing || $("session-panel").hidden) return;
    if (event.key === "y") reply(query.state, true);
    if (event.key === "n") reply(query.state, false);
    if (event.key === "s") reply(query.state, NOT_SURE);
  });
  const zone = document.body;
  zone.addEventListener("dragover", (event) => event.preventDefault());
  zone.addEventListener("drop", async (event) => {
    event.preventDefault();
    await guarded(async () => {
      try {
        await takeDropped([...event.dataTransfer.files]);
      } catch (error) {
        // The inputs keep what they held; the zone no longer claims a drop.
        $("drop-zone").textContent = dropHint;
        error.title ||= "The dropped files were not taken";
        throw error;
      }
      await renderStart();
    });
  });
  setUpParticipant();
  window.addEventListener("hashchange", route);
  route();
}

setUp();
