// A session in words and in the drawing: a state's label wherever the
// session names it, the stages of a policy, the status, the outcome's
// sentences, and a model drawn with its legend (or why it is not).

import { DRAW_LIMIT, draw, legend, stateCount, swatch } from "./draw.js";
import { $, show } from "./dom.js";
import { page } from "./state.js";
import { listOf, progressWords, quoter, routeSentence, valueSentence } from "./words.js";

/**
 * Draws `robot` in `frame` with its legend, or says why it is not drawn.
 * `caption` opens the legend; `whole` starts with the whole model in view.
 */
export function showDrawing(frame, legendNode, robot, view, key, note = null, caption = "", whole = false) {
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

/** A state's label, from wherever the session names it. */
export function labelOf(state) {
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
export function shownPolicy(outcome) {
  if (!outcome) return null;
  return outcome.kind === "achievable" ? outcome : outcome.best_effort;
}

/** The stages of a policy: its rules grouped by what it has passed (or by its place in its order). */
export function stages(policy) {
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

export function sessionStatus(body) {
  if (!body) return "Loading the session\u2026";
  const doing = progressWords(body.progress);
  return {
    queued: "Waiting for a worker to start",
    computing: `Computing${doing}`,
    awaiting_answer: "A question is waiting for you",
    finished: "Finished",
    failed: `Failed: ${body.failure}`,
  }[body.status] || body.status;
}

export function renderOutcome(body) {
  const outcome = body.outcome;
  const policy = shownPolicy(outcome);
  const discount = body.options?.discount ?? page.current.request?.options?.discount;
  const said = [];
  const detail = [];
  if (outcome.kind === "achievable") {
    said.push(routeSentence(outcome) || "A route honours every place you want.");
    const asked = (body.answers || []).length > 0;
    const unsure = (body.answers || []).some((a) => a.not_sure);
    const kinds = unsure ? "each place you said yes to, were not sure of, or were not asked about" : "each place you said yes to or were not asked about";
    if (!outcome.subgoals.length) detail.push("No place had to be kept on the way.");
    else detail.push(`Whenever it gets there it has passed ${listOf(outcome.subgoals.map(labelOf))}${asked ? `: ${kinds}` : ""}.`);
    const left = outcome.left_out || [];
    if (left.length) {
      const chance = Math.round(100 * outcome.honour_probability);
      const one = left.length === 1;
      detail.push(`It leaves out ${listOf(left.map(labelOf))}, which you were not sure of: no route passes ${one ? "it" : "them"} together with the places it keeps.`);
      detail.push(one ? `The chance that you do not want it is about ${chance}%.` : `The chance that you want none of them is about ${chance}%.`);
    }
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
