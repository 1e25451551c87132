// The page: pick or load models, start a session (or a scenario for many
// people), follow it, answer, see the outcome in words and the route on
// the drawing. Routes: `#/` (start), `#/sessions/{id}` (a session; its
// models are kept for this tab so a reload draws it again),
// `#/scenarios/{id}` (a scenario and its answers so far) and
// `#/scenarios/{id}/new` (starts a session of it and shows that session),
// and `#/join/{id}/{join_key}` (the participant's page: participant.js).
import { ApiError, answer, createScenario, createSession, examples, joinScenario, nextChange, questions, readSession, sessionRequest, setToken } from "./api.js";
import { DRAW_LIMIT, draw, legend, stateCount, swatch } from "./draw.js";
import { Frame } from "./frame.js";
import { PHASES, listOf, quoter, routeSentence, short, valueSentence } from "./words.js";
import { arrange, readModelFile } from "./files.js";
import { SCENARIO_MODEL_KEY, closeShown, copyShare, download, followScenario, leaveScenario, render as renderScenario, scenarioShown } from "./scenario.js";
import { joinAddress, leaveParticipant, openParticipant, setUpParticipant } from "./participant.js";
import { $, show } from "./dom.js";

const MODEL_KEY = (id) => `implicit-goals:model:${id}`;

/** What each bundled example is, in two sentences. */
const ABOUT = {
  museum: "A tourist goes from their hotel to the museum, and in their picture of the city every way there crosses the river bridge or the city centre, so they would never say that they want to see either. The robot also knows a metro that skips both, so before taking it, it asks whether the route should pass them.",
  grid: "A 5 by 5 grid with a block of walls in the middle, two one-way doors (the grey wedges) and moves that slip sideways one time in ten; the robot may go round either side to the goal. Each of the two human models believes in one route only, along the top and the right or along the left and the bottom, so every cell on it seems unavoidable, and the robot asks which of those cells you want to pass.",
  files: "Your own models: the robot's model and the human models (a JSON array of them, or one file each), in any form the service reads: tabular or grid JSON, DRN files as Storm writes them, or the JSON forms for gymnasium and PRISM that docs/api.md describes. A tabular or grid robot model is drawn here once chosen; models in other tools' forms are drawn when the session starts.",
};

const FIELDS = {
  achievement: "Achievement",
  strategy: "Strategy",
  discount: "Discount",
  prior: "Prior",
  cost: "Cost of one question",
};

/** What the page holds between events: one object, so that what changes is found in one place. */
const page = {
  following: null, // the id of the session being followed
  current: null, // {id, body, request, etag, questions, shown}
  stepIndex: 0, // the stage of the policy shown
  pendingAction: null, // retried after a token is given
  fileNames: { robot: null, humans: [] }, // the files the models of "My own model files" came from
  exampleModels: null,
  startFrame: null,
  sessionFrame: null,
  scenarioFrame: null,
  joining: null, // the scenario a session is being started from
  choosing: null, // the candidate the in-page choice is about
};

function store(key, value) {
  try {
    sessionStorage.setItem(key, value);
  } catch { /* too large for this tab's storage: fetched again when needed */ }
}

// ------------------------------------------------------------ errors

function clearFieldErrors() {
  for (const field of Object.keys(FIELDS)) setFieldError(field, null);
}

function setFieldError(field, message) {
  const input = $(field);
  const slot = $(`${field}-error`);
  if (!input || !slot) return false;
  slot.textContent = message || "";
  slot.hidden = !message;
  if (message) input.setAttribute("aria-invalid", "true");
  else input.removeAttribute("aria-invalid");
  return true;
}

function showErrors(error) {
  const list = $("error-list");
  list.replaceChildren();
  // The service refused it, or the page could not send it at all.
  $("errors-title").textContent = error instanceof ApiError ? "The request was refused"
    : error instanceof TypeError ? "The service could not be reached" : error.title || "Nothing was sent";
  let sentences;
  if (error instanceof ApiError && error.errors.length) {
    // Errors about an option go to its field as well.
    sentences = error.errors.map((e) => {
      const field = /^\/options\/([a-z_]+)$/.exec(e.pointer || "")?.[1];
      if (field && setFieldError(field, sentence(e.message))) return `${FIELDS[field]}: ${e.message}`;
      return `${e.pointer || "the body"}${fileOf(e.pointer)}: ${e.message}`;
    });
  } else {
    sentences = error instanceof ApiError ? error.sentences : [String(error.message || error)];
  }
  for (const words of sentences) {
    const item = document.createElement("li");
    item.textContent = words;
    list.appendChild(item);
  }
  show("errors", true);
  // Where it came from may be far down the page (Start, on a phone).
  $("errors").scrollIntoView({ block: "start" });
  $("errors").focus({ preventScroll: true });
}

/** " (in robot.json)" where a pointer lands in a model that came from a file. */
function fileOf(pointer) {
  if ($("example").value !== "files") return "";
  const [, part, index] = /^\/(robot|humans)(?:\/(\d+))?(?:\/|$)/.exec(pointer || "") || [];
  let name = null;
  if (part === "robot") name = page.fileNames.robot;
  else if (part === "humans") name = index === undefined ? [...new Set(page.fileNames.humans)].join(", ") : page.fileNames.humans[Number(index)];
  return name ? ` (in ${name})` : "";
}

/** "the discount must be…" as a sentence: capital first, full stop last. */
function sentence(message) {
  const text = String(message).trim();
  const capital = text.charAt(0).toUpperCase() + text.slice(1);
  return /[.!?]$/.test(capital) ? capital : `${capital}.`;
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
      page.pendingAction = action;
      show("token-panel", true);
      $("token-input").focus();
    } else {
      showErrors(error);
    }
  }
}

// ------------------------------------------------------------ the start view

/** The models in the two file inputs, each where it belongs (see `arrange`). */
async function chosenFiles() {
  const robotFile = $("robot-file").files[0];
  const read = await Promise.all([...(robotFile ? [robotFile] : []), ...$("humans-file").files].map(readModelFile));
  // Without a robot file, the robot's model is the one file that is not a
  // JSON array, when there is exactly one; otherwise there is no telling.
  const single = read.length > 1 && read.filter((f) => !Array.isArray(f.model)).length === 1;
  return robotFile || single ? { ...arrange(read), read } : { robot: null, humans: [], read };
}

/** A number typed in a field, or an error sentence. */
function numberIn(field, words) {
  const typed = $(field).value.trim();
  if (typed === "") return { error: `Give ${words}.` };
  if (/^-?\d+,\d+$/.test(typed)) return { error: `\u201c${typed}\u201d is not a number here: write it with a point (${typed.replace(",", ".")}).` };
  const value = Number(typed);
  if (!Number.isFinite(value)) return { error: `\u201c${typed}\u201d is not a number: give ${words}.` };
  return { value, typed };
}

/** The options as typed, or the error sentence of each wrong field. */
function readOptions() {
  const errors = {};
  const options = { achievement: $("achievement").value, strategy: $("strategy").value };
  const discount = numberIn("discount", "a number between 0 and 1, both excluded (for example 0.95)");
  if (discount.error) errors.discount = discount.error;
  else if (!(discount.value > 0 && discount.value < 1)) errors.discount = `The discount must be between 0 and 1, both excluded (for example 0.95); ${discount.typed} is not.`;
  else options.discount = discount.value;
  const prior = $("prior").value.trim();
  if (prior.toLowerCase() === "frequency") {
    options.prior = "frequency";
  } else {
    const said = numberIn("prior", "a probability between 0 and 1, both excluded (for example 0.5), or the word \u201cfrequency\u201d");
    if (said.error) errors.prior = said.error.replace("is not a number: give", "is neither a probability nor \u201cfrequency\u201d: give");
    else if (!(said.value > 0 && said.value < 1)) errors.prior = `A prior must be a probability between 0 and 1, both excluded (for example 0.5), or the word \u201cfrequency\u201d; ${said.typed} is not.`;
    else options.prior = said.value;
  }
  const cost = numberIn("cost", "a number above 0 (for example 1)");
  if (cost.error) errors.cost = cost.error;
  else if (!(cost.value > 0)) errors.cost = `The cost of a question must be above 0 (for example 1); ${cost.typed} is not.`;
  else options.cost = cost.value;
  return { options, errors };
}

async function models() {
  const example = $("example").value;
  if (example === "files") {
    const { robot, humans, read } = await chosenFiles();
    if (!read.length) throw new Error("Choose the robot's model and the human models, or drop their files on the page.");
    if (!robot) throw new Error($("robot-file").files[0] ? "Every file chosen holds a JSON array, the form of the human models: choose the robot's model too." : "Choose the robot's model too.");
    if (!humans.length) throw new Error(`${robot.name} is the robot's model: choose the human models too.`);
    page.fileNames.robot = robot.name;
    page.fileNames.humans = humans.map((h) => h.name);
    return [robot.model, humans.map((h) => h.model)];
  }
  page.exampleModels ||= await examples();
  const { robot, humans } = page.exampleModels[example];
  return [robot, humans];
}

/** The scenario's `refit_every` as typed, or its error sentence. */
function readRefit() {
  const typed = $("refit-every").value.trim();
  const value = Number(typed);
  return /^\d+$/.test(typed) && value >= 1 && value <= 10000
    ? { value }
    : { error: `Give a whole number of finished sessions from 1 to 10000 (for example 10)${typed ? `; ${typed} is not one` : ""}.` };
}

async function start(event) {
  event.preventDefault();
  clearFieldErrors();
  const { options, errors } = readOptions();
  const refit = forMany() && $("learn").checked ? readRefit() : null;
  if (refit?.error) errors["refit-every"] = refit.error;
  const wrong = Object.keys(errors);
  if (wrong.length) {
    // Nothing is sent while an option is wrong.
    for (const field of wrong) setFieldError(field, errors[field]);
    clearErrors();
    $(wrong[0]).focus();
    return;
  }
  await guarded(async () => {
    const [robot, humans] = await models();
    const request = { robot, humans, options };
    if (forMany()) {
      const name = $("scenario-name").value.trim();
      const learning = refit ? { learn: true, refit_every: refit.value } : { learn: false };
      const body = await createScenario({ ...request, ...learning, ...(name ? { name } : {}) });
      store(SCENARIO_MODEL_KEY(body.id), JSON.stringify(request));
      location.hash = `#/scenarios/${body.id}`;
      return;
    }
    const body = await createSession(request);
    store(MODEL_KEY(body.id), JSON.stringify(request));
    location.hash = `#/sessions/${body.id}`;
  });
}

/** Puts dropped files into the two inputs, where their forms say (see `arrange`), so the page shows and reads them like picked ones. */
async function takeDropped(files) {
  if (files.length < 2) throw new Error("Drop the robot's model and the human models together: two files or more, in any order.");
  const read = await Promise.all(files.map(readModelFile));
  const { robot } = arrange(read);
  if (!robot) throw new Error(`Each of ${listOf(files.map((f) => f.name))} holds a JSON array, the form of the human models: drop the robot's model with them.`);
  const at = read.indexOf(robot);
  const others = files.filter((_, index) => index !== at);
  $("robot-file").files = fileList([files[at]]);
  $("humans-file").files = fileList(others);
  $("example").value = "files";
  $("drop-zone").textContent = `Dropped: ${robot.name} as the robot's model, ${listOf(others.map((f) => f.name))} as the human models.`;
}

/** `files` as a FileList, to put into a file input. */
function fileList(files) {
  const transfer = new DataTransfer();
  for (const file of files) transfer.items.add(file);
  return transfer.files;
}

/** Whether the start form makes a scenario for many people rather than a session. */
const forMany = () => $("audience-many").checked;

function renderAudience() {
  const many = forMany();
  show("scenario-fields", many);
  show("refit-field", many && $("learn").checked);
  $("start").textContent = many ? "Create the scenario" : "Start";
}

const EMPTY_VIEW = () => ({ candidates: new Set(), unachievable: new Set(), answers: new Map(), asked: null, route: null, rules: [], onChoose: null });

/** The start view: what the chosen example is, and its robot model drawn. */
async function renderStart() {
  const example = $("example").value;
  $("example-about").textContent = ABOUT[example] || "";
  show("file-inputs", example === "files");
  let robot = null;
  let note = null;
  try {
    if (example === "files") {
      const chosen = await chosenFiles();
      robot = chosen.robot?.model ?? null;
      if (!robot) note = chosen.read.length && $("robot-file").files[0]
        ? `${chosen.read.map((f) => f.name).join(" and ")}: a JSON array, the form of the human models; choose the robot's model too to see it here.`
        : "Choose or drop the model files to see the robot's model here.";
    } else {
      page.exampleModels ||= await examples();
      robot = page.exampleModels[example].robot;
    }
  } catch (error) {
    note = String(error.message || error);
  }
  if (example !== $("example").value) return; // chosen again meanwhile
  showDrawing(page.startFrame, $("start-legend"), robot, EMPTY_VIEW(), `start:${example}:${Math.random()}`, note, "The robot's model, as the robot sees the task.");
}

/**
 * Draws `robot` in `frame` with its legend, or says why it is not drawn.
 * `caption` opens the legend; `whole` starts with the whole model in view.
 */
function showDrawing(frame, legendNode, robot, view, key, note = null, caption = "", whole = false) {
  legendNode.replaceChildren();
  const drawn = robot && !note ? draw(robot, view) : null;
  if (drawn) {
    // The start view shows the whole task first; an outcome its whole route.
    const overview = frame === page.startFrame;
    frame.show(drawn.svg, { ...drawn, whole, overview, route: whole ? view.route : null, lead: whole && !view.asked && Boolean(view.route?.length) }, key);
    if (caption) {
      const lead = document.createElement("p");
      lead.textContent = caption;
      legendNode.appendChild(lead);
    }
    const list = document.createElement("ul");
    list.className = "legend";
    for (const [kind, words] of legend(robot, view)) {
      const item = document.createElement("li");
      item.append(swatch(kind, Boolean(robot.grid)), document.createTextNode(words));
      list.appendChild(item);
    }
    legendNode.appendChild(list);
    return true;
  }
  const box = document.createElement("div");
  box.className = "not-drawn";
  const words = document.createElement("p");
  if (note) words.textContent = note;
  else if (!robot) words.textContent = frame === page.sessionFrame ? "The models of this session could not be read, so there is no drawing." : "The models could not be read, so there is no drawing.";
  else if (stateCount(robot) > DRAW_LIMIT) words.textContent = `This model has ${stateCount(robot).toLocaleString("en")} states: too many to draw usefully, so its candidates and, once known, its route are listed instead.`;
  else if (frame === page.startFrame) words.textContent = "This robot model is in another tool's form; the service reads it when the session starts, and it is drawn then.";
  else words.textContent = "This model came in another tool's form and could not be read back for drawing; the candidates are listed below.";
  box.appendChild(words);
  if (view.route && view.route.length) {
    const title = document.createElement("p");
    title.textContent = "The route, in visiting order:";
    const list = document.createElement("ol");
    list.id = "route-list";
    for (const id of view.route) {
      const item = document.createElement("li");
      item.textContent = labelOf(id);
      list.appendChild(item);
    }
    box.append(title, list);
  }
  frame.showElement(box);
  return false;
}

// ------------------------------------------------------------ the session view

/** A state's label, from wherever the session names it. */
function labelOf(state) {
  const body = page.current?.body;
  const candidate = body?.candidates?.find((c) => c.state === state);
  if (candidate) return candidate.label;
  for (const outcome of [body?.outcome, body?.outcome?.best_effort]) {
    const step = outcome?.route?.find?.((r) => r.state === state);
    if (step) return step.label ?? state;
  }
  const robot = page.current?.request?.robot;
  if (Array.isArray(robot?.states)) {
    const found = robot.states.find((s) => (typeof s === "string" ? s : s.id) === state);
    if (found && typeof found === "object" && found.label) return found.label;
  }
  const cell = /^r(\d+)c(\d+)$/.exec(state);
  if (cell && robot?.grid) return `row ${cell[1]}, column ${cell[2]}`;
  return state;
}

/** The policy an outcome shows: its own, or the best effort of an infeasible one. */
function shownPolicy(outcome) {
  if (!outcome) return null;
  return outcome.kind === "achievable" ? outcome : outcome.best_effort;
}

/** The stages of a policy: its rules grouped by what it has passed (or by its place in its order). */
function stages(policy) {
  if (!policy?.policy) return [];
  const groups = new Map();
  const order = policy.policy.order || [];
  for (const rule of policy.policy.rules) {
    let key;
    let words;
    if ("progress" in rule) {
      key = `p${rule.progress}`;
      words = rule.progress < order.length
        ? `heading for ${quoted(labelOf(order[rule.progress]))}, place ${rule.progress + 1} of ${order.length} in the order it takes them`
        : "every place to keep passed, heading for the goal";
    } else {
      key = `v${[...rule.visited].sort().join("\u0000")}`;
      words = rule.visited.length ? `after passing ${listOf(rule.visited.map(labelOf))}` : "before passing any of the places to keep";
    }
    if (!groups.has(key)) groups.set(key, { words, rules: [], passed: "progress" in rule ? rule.progress : rule.visited.length });
    groups.get(key).rules.push(rule);
  }
  // The stages in the order a run meets them: fewer places passed first.
  return [...groups.values()].sort((a, b) => a.passed - b.passed);
}

function quoted(label) {
  return quoter([label])(label);
}

function goalWords(policy) {
  const route = policy?.route;
  if (Array.isArray(route) && route.length) return quoted(route[route.length - 1].label ?? route[route.length - 1].state);
  const robot = page.current?.request?.robot;
  if (Array.isArray(robot?.goals) && robot.goals.length === 1) return quoted(labelOf(robot.goals[0]));
  return "the goal";
}

function sessionStatus(body) {
  if (!body) return "Loading the session\u2026";
  const progress = body.progress;
  const doing = progress ? `: ${PHASES[progress.phase] || progress.phase} (step ${progress.done} of ${progress.total})` : "";
  return {
    queued: "Waiting for a worker to start",
    computing: `Computing${doing}`,
    awaiting_answer: "A question is waiting for you",
    finished: "Finished",
    failed: `Failed: ${body.failure}`,
  }[body.status] || body.status;
}

function renderOutcome(body) {
  const outcome = body.outcome;
  const policy = shownPolicy(outcome);
  const discount = body.options?.discount ?? page.current.request?.options?.discount;
  const said = [];
  const detail = [];
  if (outcome.kind === "achievable") {
    said.push(routeSentence(outcome) || "A route honours every place you want.");
    const asked = (body.answers || []).length > 0;
    if (!outcome.subgoals.length) detail.push("No place had to be kept on the way.");
    else detail.push(`Whenever it gets there it has passed ${listOf(outcome.subgoals.map(labelOf))}${asked ? ": each place you said yes to or were not asked about" : ""}.`);
    if (!asked && (body.candidates || []).length) {
      detail.push(body.candidates.length === 1
        ? "No question was needed: the route passes the one candidate, so it keeps it whether you want it or not."
        : "No question was needed: one route passes every candidate, so it keeps each whether you want it or not.");
    }
  } else {
    const confirmed = outcome.confirmed.map(labelOf);
    const core = outcome.unachievable_core.map(labelOf);
    said.push(`No route of the robot can pass ${core.length === 1 ? "" : core.length === 2 ? "both " : "all of "}${listOf(core)}, which you said yes to.`);
    if (confirmed.length > core.length) detail.push(`You said yes to ${listOf(confirmed)}.`);
    if (policy) {
      const route = routeSentence(policy);
      detail.push(`The closest it can come: ${route ? route.charAt(0).toLowerCase() + route.slice(1) : "a route"}`);
      detail.push(policy.subgoals.length ? `It keeps ${listOf(policy.subgoals.map(labelOf))}, the most of them that go together.` : "It keeps none of them.");
    } else {
      detail.push("No route keeps any of them either.");
    }
  }
  $("outcome").textContent = said.join(" ");
  $("outcome-detail").textContent = detail.join(" ");
  $("outcome-value").textContent = policy ? valueSentence(policy.value, discount, goalWords(policy), policy.value_exact) : "";
  show("outcome-value", Boolean(policy));
}

/** Forgets everything shown of a session: its outcome, stages, route, questions and any open choice. */
function resetSession() {
  closeChoice();
  page.stepIndex = 0;
  for (const id of ["question-panel", "outcome-panel", "policy-steps", "steps", "candidates-none", "download"]) show(id, false);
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
  if (page.choosing && (body.status !== "awaiting_answer" || (body.answers || []).some((a) => a.state === page.choosing))) closeChoice();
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

/** The session's answers: Map state -> is a subgoal. */
function answersOf(body) {
  return new Map((body.answers || []).map((a) => [a.state, a.is_subgoal]));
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
    ? "The session is finished; these are the places that were candidates."
    : `${what} While questions remain, you may answer about any of them, here or on the drawing.`;
  const kept = new Set(finished ? shownPolicy(body.outcome)?.subgoals || [] : []);
  const unachievable = new Set(body.unachievable || []);
  const answers = answersOf(body);
  show("candidates-none", (body.candidates || []).length === 0 && body.status !== "queued" && body.status !== "computing");
  const notesOf = (c) => {
    const notes = [];
    if (unachievable.has(c.state)) notes.push("no route of the robot can pass it");
    if (answers.has(c.state)) notes.push(answers.get(c.state) ? "you said yes" : "you said no");
    if (query && query.state === c.state) notes.push("asked now");
    if (finished && !answers.has(c.state)) notes.push(!kept.has(c.state) ? "not asked"
      : body.candidates.length === 1 ? "not asked: kept, since the route can pass it" : "not asked: kept, since it could be had together with the rest");
    return notes;
  };
  const open = (c) => body.status === "awaiting_answer" && !answers.has(c.state);
  $("candidates").replaceChildren(...(body.candidates || []).map((c) => candidateItem(c, notesOf(c), open(c))));
}

/** One candidate of the list: its name, its notes, Yes and No when `answerable`, and why it is one. */
function candidateItem(c, notes, answerable) {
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
  if (answerable) {
    const buttons = document.createElement("span");
    buttons.className = "buttons";
    for (const [word, value] of [["Yes", true], ["No", false]]) {
      const button = document.createElement("button");
      button.type = "button";
      button.textContent = word;
      button.setAttribute("aria-label", `${word} to ${c.label}`);
      button.addEventListener("click", () => reply(c.state, value));
      buttons.appendChild(button);
    }
    item.appendChild(buttons);
  }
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

/** A candidate chosen on the drawing: Yes, No or Cancel, in the page. */
function openChoice(state) {
  const dialog = $("choice");
  const words = page.current?.questions?.get(state);
  const label = labelOf(state);
  page.choosing = state;
  $("choice-question").textContent = words?.question || `Do you want the route to pass through ${label}?`;
  $("choice-explanation").textContent = words?.explanation || "";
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

function chosen(isSubgoal) {
  const state = page.choosing;
  closeChoice();
  if (state != null) reply(state, isSubgoal);
}

async function reply(state, isSubgoal) {
  if (!page.current) return;
  await guarded(async () => {
    // The time to answer the question shown; none for a place chosen unasked.
    const shown = page.current.shown?.state === state ? page.current.shown : null;
    const responseMs = shown ? Math.round(performance.now() - shown.at) : null;
    page.current.body = await answer(page.current.id, state, isSubgoal, { responseMs });
    render();
    // Where the answer came from may be gone: keyboard focus goes on to
    // the next question, or to the outcome.
    const lost = !document.activeElement || document.activeElement === document.body;
    if (lost) (page.current.body.next_query ? $("yes") : $("outcome")).focus();
  });
}

// ------------------------------------------------------------ page.following a session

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
  $("choice-yes").addEventListener("click", () => chosen(true));
  $("choice-no").addEventListener("click", () => chosen(false));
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
      return;
    }
    const query = page.current?.body?.next_query;
    const typing = ["INPUT", "SELECT", "TEXTAREA"].includes(document.activeElement?.tagName);
    if (!query || typing || $("session-panel").hidden) return;
    if (event.key === "y") reply(query.state, true);
    if (event.key === "n") reply(query.state, false);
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
