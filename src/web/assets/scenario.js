// The scenario view, `#/scenarios/{id}`: one task computed once, from which
// many people's sessions start. It shows the task drawn, the address to
// share with participants (its join path), the answers so far as pictures, the prior
// new sessions start from, and the study data to download. It follows the
// scenario with held reads (`?wait=` with `If-None-Match`), never polling.

import { ApiError, closeScenario, readScenario, scenarioRequest, studyPages, studyRows } from "./api.js";
import { candidatesChart, conditionOutcomesChart, conditionQuestionsChart, conditionTimesChart, outcomesChart, probabilityBar, questionsChart, questionsLegend, swatch } from "./charts.js";
import { chance, comparisonSentence, progressWords, questionsWord, short } from "./words.js";
import { $, show } from "./dom.js";

export const SCENARIO_MODEL_KEY = (id) => `implicit-goals:scenario-model:${id}`;

let following = null; // the id of the scenario being followed
let shown = null; // {id, body, request, rows, rowsFor, study, readAllAt}
let hooks = null;

/**
 * The absolute address for the scenario's participants: its join path (the
 * participant's page, with the join key), or for a scenario stored before
 * join keys the page that starts a session of it.
 */
export function shareAddress(body) {
  if (body.join_path) return `${location.origin}${location.pathname}${body.join_path.replace(/^\//, "")}`;
  return `${location.origin}${location.pathname}#/scenarios/${encodeURIComponent(body.id)}/new`;
}

function scenarioStatus(body) {
  if (body.closed_at && ready(body)) return "Closed to new participants: those who joined before can still finish";
  const doing = progressWords(body.progress);
  return {
    queued: "Waiting for a worker to start computing it",
    computing: `Computing${doing}`,
    awaiting_answer: "Ready: every session started from the address below gets its first question at once",
    finished: "Ready: every session started from the address below gets its first question at once",
    failed: `Failed: ${body.failure}`,
  }[body.status] || body.status;
}

const ready = (body) => body && (body.status === "awaiting_answer" || body.status === "finished");

/** Stops following any scenario. */
export function leaveScenario() {
  following = null;
  shown = null;
}

/**
 * Follows scenario `id` until another view is shown. `with`: {showDrawing(frame,
 * legend, robot, view, key, note, caption, whole), frame, showErrors(error),
 * showMissing(words), askToken(retry)}.
 */
export async function followScenario(id, given) {
  hooks = given;
  following = id;
  let stored = null;
  try { stored = JSON.parse(sessionStorage.getItem(SCENARIO_MODEL_KEY(id)) || "null"); } catch { /* read again */ }
  shown = { id, body: null, request: stored, rows: null, rowsFor: null, study: null, readAllAt: 0, etag: null };
  for (const slot of ["scenario-counts", "scenario-status", "share-copied", "prior-about"]) $(slot).textContent = "";
  $("scenario-title").textContent = "Scenario";
  $("scenario-status").textContent = "Loading the scenario\u2026";
  show("share", false);
  show("scenario-results", false);
  hooks.frame.showElement(document.createElement("div"));
  $("scenario-legend").replaceChildren();
  show("scenario-panel", true);
  const drawable = (request) => Boolean(request?.robot && (request.robot.grid || Array.isArray(request.robot.states)));
  const models = drawable(stored) ? Promise.resolve() : scenarioRequest(id, "tabular").then((request) => {
    if (shown?.id !== id) return;
    shown.request = request;
    try { sessionStorage.setItem(SCENARIO_MODEL_KEY(id), JSON.stringify(request)); } catch { /* too large */ }
  }).catch((error) => {
    if (!(error instanceof ApiError && (error.status === 401 || error.status === 404))) hooks.showErrors(error);
  });
  let first = true;
  let failures = 0;
  let drawn = false;
  while (following === id) {
    try {
      // The first read is never held; then held while computing, then until it changes.
      const { body, etag } = first ? await readScenario(id) : await readScenario(id, { etag: shown.etag, wait: true });
      first = false;
      failures = 0;
      if (following !== id) return;
      if (!body) continue;
      shown.body = body;
      shown.etag = etag;
      if (ready(body) && shown.rowsFor !== body.stats?.finished) {
        // Only the pages after the full ones read before, but every page
        // again now and then: sessions finish out of the order they joined.
        const again = Date.now() - shown.readAllAt > 60000;
        shown.study = await studyRows(id, shown.study, again);
        if (again) shown.readAllAt = Date.now();
        shown.rows = shown.study.rows;
        shown.rowsFor = body.stats?.finished;
      }
      if (!drawn || ready(body)) {
        await models;
        drawn = true;
      }
      if (following !== id) return;
      render();
      if (body.status === "failed") return;
      // Many people answering change it often: at most one read a second.
      await new Promise((resolve) => setTimeout(resolve, 1000));
    } catch (error) {
      if (following !== id) return;
      if (error instanceof ApiError) {
        if (error.status === 404) hooks.showMissing(`There is no scenario ${id}: it may have expired or been deleted.`);
        else if (error.status === 401) hooks.askToken(() => followScenario(id, hooks));
        else hooks.showErrors(error);
        return;
      }
      // The connection dropped: try again, a little later each time.
      failures += 1;
      $("scenario-status").textContent = "The connection to the service was lost; trying again\u2026";
      await new Promise((resolve) => setTimeout(resolve, Math.min(10000, 500 * 2 ** failures)));
      first = true;
    }
  }
}

/** Draws the scenario as it is now (again at a new width). */
export function render() {
  if (!shown?.body) return;
  const { id, body, request } = shown;
  $("scenario-title").textContent = body.name ? `Scenario: ${body.name}` : "Scenario";
  $("scenario-status").textContent = scenarioStatus(body);
  const open = ready(body);
  show("share", open);
  if (open) {
    $("share-link").value = shareAddress(body);
    $("share-closed").textContent = body.closed_at
      ? `Closed to new participants on ${new Date(body.closed_at).toLocaleString("en-GB", { dateStyle: "medium", timeStyle: "short" })}; those who joined before can still finish.`
      : "";
    show("share-closed", Boolean(body.closed_at));
    show("share-close", !body.closed_at);
    $("share-open").href = `#/scenarios/${encodeURIComponent(id)}/new`;
  }
  const candidates = body.candidates || [];
  const view = {
    candidates: new Set(candidates.map((c) => c.state)),
    unachievable: new Set(body.unachievable || []),
    answers: new Map(),
    asked: null,
    route: null,
    rules: [],
    onChoose: null,
  };
  const caption = open
    ? (candidates.length ? "The robot's model; the candidates, the places each session may ask about, are marked." : "The robot's model: no place is unavoidable in any way a person might see the task, so its sessions ask nothing.")
    : "The robot's model, as the robot sees the task.";
  hooks.showDrawing(hooks.frame, $("scenario-legend"), request?.robot || null, view, `scenario:${id}:${open}`, null, caption);
  show("scenario-results", open);
  if (open) renderResults(body);
}

function width(host) {
  return Math.max(240, Math.floor(host.clientWidth || host.parentElement?.clientWidth || 320));
}

function renderResults(body) {
  const stats = body.stats || {};
  const finished = stats.finished ?? 0;
  const started = stats.sessions ?? 0;
  const mean = stats.questions?.mean;
  const sd = stats.questions?.sd;
  const counts = [`${started} ${started === 1 ? "session" : "sessions"} started, ${finished} finished.`];
  if (finished && mean != null) counts.push(`They asked ${short(mean)} ${mean === 1 ? "question" : "questions"} on average${sd != null && finished > 1 ? ` (standard deviation ${short(sd)}, dividing by the number of sessions)` : ""}.`);
  const expectedCost = body.expected_cost;
  if (expectedCost?.strategy != null) {
    const perQuestion = body.options?.cost;
    counts.push(perQuestion == null || perQuestion === 1
      ? `Expected: ${questionsWord(expectedCost.strategy)} a session${expectedCost.query_all != null ? `, against ${questionsWord(expectedCost.query_all)} when asking about every candidate` : ""}.`
      : `Expected cost of the questions: ${short(expectedCost.strategy)} a session${expectedCost.query_all != null ? `, against ${short(expectedCost.query_all)} when asking about every candidate` : ""}.`);
  }
  $("scenario-counts").textContent = counts.join(" ");

  const labels = new Map((body.candidates || []).map((c) => [c.state, c.label]));
  const rows = shown.rows || [];
  const expected = body.expected_cost?.strategy;
  // The expected cost is counted in questions only when a question costs 1.
  const cost = body.options?.cost;
  const expectedQuestions = cost == null || cost === 1 ? expected ?? null : null;
  const questionsHost = $("chart-questions");
  questionsHost.replaceChildren(questionsChart(rows.map((r) => r.questions), width(questionsHost), expectedQuestions));
  fillLegend($("chart-questions-legend"), questionsLegend(expectedQuestions).slice(rows.length ? 0 : 2));

  const candidatesHost = $("chart-candidates");
  const perCandidate = new Map((stats.candidates || []).map((c) => [c.state, c]));
  const bars = (body.candidates || []).map((c) => ({ state: c.state, label: labels.get(c.state) || c.state, asked: 0, confirmed: 0, denied: 0, ...(perCandidate.get(c.state) || {}) }));
  candidatesHost.replaceChildren(candidatesChart(bars, width(candidatesHost)));
  fillLegend($("chart-candidates-legend"), bars.length ? [[swatch("yes"), "yes: the route must pass it"], [swatch("no"), "no"]] : []);

  const outcomesHost = $("chart-outcomes");
  outcomesHost.replaceChildren(outcomesChart(stats.outcomes, width(outcomesHost)));

  renderConditions(body);
  renderPrior(body, labels);
}

/** The conditions side by side, with each against the first in a sentence; hidden for a scenario of one. */
function renderConditions(body) {
  const conditions = body.stats?.conditions || [];
  const several = conditions.length > 1;
  show("conditions-section", several);
  if (!several) return;
  const finished = new Map(conditions.map((c) => [c.name, c.finished]));
  const sentences = $("comparison-sentences");
  sentences.replaceChildren(...(body.stats.comparison || []).map((entry) => {
    const item = document.createElement("li");
    item.textContent = comparisonSentence(entry, finished);
    return item;
  }));
  const expected = new Map((body.conditions || []).map((c) => [c.name, c]));
  const rows = conditions.map((c) => {
    const row = document.createElement("tr");
    const name = document.createElement("th");
    name.scope = "row";
    name.textContent = c.name;
    const q = c.questions || {};
    const cost = expected.get(c.name)?.expected_cost?.strategy;
    const perQuestion = expected.get(c.name)?.options?.cost;
    const cells = [
      String(c.sessions),
      String(c.finished),
      String(c.abandoned),
      q.mean == null ? "—" : q.ci95 ? `${short(q.mean)} (${short(q.ci95[0])} to ${short(q.ci95[1])})` : `${short(q.mean)} (one person)`,
      cost == null ? "—" : perQuestion == null || perQuestion === 1 ? short(cost) : `cost ${short(cost)}`,
      c.response_ms?.median == null ? "—" : `${short(c.response_ms.median / 1000)} s`,
    ];
    row.append(name, ...cells.map((words) => {
      const cell = document.createElement("td");
      cell.textContent = words;
      return cell;
    }));
    return row;
  });
  $("conditions-table").tBodies[0].replaceChildren(...rows);
  for (const [host, chart] of [["chart-condition-questions", conditionQuestionsChart], ["chart-condition-times", conditionTimesChart], ["chart-condition-outcomes", conditionOutcomesChart]]) {
    $(host).replaceChildren(chart(conditions, width($(host))));
  }
}

function fillLegend(list, entries) {
  list.replaceChildren();
  for (const [mark, words] of entries) {
    const item = document.createElement("li");
    item.append(mark, document.createTextNode(words));
    list.appendChild(item);
  }
  list.hidden = entries.length === 0;
}

function renderPrior(body, labels) {
  const prior = body.prior;
  const about = [];
  if (!prior) {
    $("prior-about").textContent = "";
    show("prior-scroll", false);
    return;
  }
  if (body.learn) {
    about.push(prior.sessions_used
      ? `Learned from the answers: version ${prior.version}, fitted to ${prior.sessions_used} finished ${prior.sessions_used === 1 ? "session" : "sessions"}.`
      : "Learning from the answers: this is the starting prior, until enough sessions have finished to fit one.");
    if (prior.bic != null) about.push(`Its fit: log-likelihood ${short(prior.log_likelihood)}, BIC ${short(prior.bic)}.`);
  } else {
    about.push("Fixed: this scenario does not learn from answers, so every session starts from this prior.");
  }
  $("prior-about").textContent = about.join(" ");
  const classes = prior.classes || [];
  const head = $("prior-table").tHead;
  const bodyRows = $("prior-table").tBodies[0];
  head.replaceChildren();
  bodyRows.replaceChildren();
  const top = document.createElement("tr");
  const corner = document.createElement("th");
  corner.scope = "col";
  corner.textContent = "Candidate";
  top.appendChild(corner);
  classes.forEach((c, i) => {
    const th = document.createElement("th");
    th.scope = "col";
    th.textContent = classes.length === 1 ? "Chance wanted" : `Class ${i + 1} (weight ${short(c.weight)})`;
    top.appendChild(th);
  });
  head.appendChild(top);
  const states = (body.candidates || []).map((c) => c.state);
  for (const c of classes) for (const state of Object.keys(c.p || {})) if (!states.includes(state)) states.push(state);
  for (const state of states) {
    const row = document.createElement("tr");
    const name = document.createElement("th");
    name.scope = "row";
    name.textContent = labels.get(state) || state;
    row.appendChild(name);
    for (const c of classes) {
      const cell = document.createElement("td");
      const p = c.p?.[state];
      if (typeof p === "number") {
        const number = document.createElement("span");
        number.textContent = p > 0 && p < 0.001 ? "less than 0.001" : chance(p);
        cell.append(probabilityBar(p), number);
      } else {
        cell.textContent = "\u2014";
      }
      row.appendChild(cell);
    }
    bodyRows.appendChild(row);
  }
  show("prior-scroll", states.length > 0 && classes.length > 0);
}

/** Saves `text` as a file named `name`. */
function save(text, name, type) {
  const blob = new Blob([text], { type });
  const link = document.createElement("a");
  link.href = URL.createObjectURL(blob);
  link.download = name;
  document.body.appendChild(link);
  link.click();
  link.remove();
  setTimeout(() => URL.revokeObjectURL(link.href), 1000);
}

/**
 * Saves the study data: as CSV or NDJSON, by session or (`shape`
 * "answers") by answer, with the participant ids and the sessions in
 * progress as the page's choices say.
 */
export async function download(csv, shape = null) {
  if (!shown) return;
  const id = shown.id;
  const chosen = $("download-ids").value;
  const participants = chosen === "as_given" ? null : chosen;
  const status = $("download-all").checked ? "all" : null;
  const pages = await studyPages(id, csv, { participants, shape, status });
  const name = `scenario-${id}-${shape === "answers" ? "answers" : "sessions"}`;
  if (csv) {
    // Every page opens with the header: kept once.
    const [firstPage = "", ...rest] = pages;
    const text = firstPage + rest.map((page) => page.slice(page.indexOf("\n") + 1)).join("");
    save(text, `${name}.csv`, "text/csv");
  } else {
    save(pages.join(""), `${name}.ndjson`, "application/x-ndjson");
  }
}

let copiedShown = null;

/** Copies the address to share; says so for a few seconds, or selects it to copy by hand. */
/** Closes the scenario shown to new participants. */
export async function closeShown() {
  if (!shown) return;
  shown.body = await closeScenario(shown.id);
  render();
}

export async function copyShare() {
  const input = $("share-link");
  const said = $("share-copied");
  clearTimeout(copiedShown);
  try {
    await navigator.clipboard.writeText(input.value);
    said.textContent = "Copied.";
    copiedShown = setTimeout(() => { said.textContent = ""; }, 4000);
  } catch {
    // No clipboard for scripts here (an address that is not https): the address selected instead.
    input.focus();
    input.select();
    let copied = false;
    try { copied = document.execCommand("copy"); } catch { /* not allowed either */ }
    said.textContent = copied ? "Copied." : "Selected: copy it with Ctrl+C (or \u2318C).";
  }
}

/** The id of the scenario shown, or null. */
export const scenarioShown = () => following;
