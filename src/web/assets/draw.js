// The model drawn as standalone SVG (attributes, no stylesheet, so that
// "Download SVG" saves exactly what is shown): a grid as cells (grid.js),
// a tabular model as a layered graph (graph.js); candidates, answers, the
// route and the policy on top. Everything from a model is set as text,
// never as markup.
//
// What a reader can count on: numbers have at most three significant
// digits; no text is drawn over another text, an arrowhead or a mark (each
// edge label is placed where it hits none of them, measured before it is
// drawn); a candidate's mark surrounds its own state; one-way doors are
// grey wedges, never arrows; the policy is blue arrows and edges, the
// route a pale blue band under them.

import { deadEnds, drawGraph } from "./graph.js";
import { drawGrid } from "./grid.js";
import { NOT_SURE } from "./api.js";
import { CANDIDATE, DOOR, EDGE, INK, POLICY, ROUTE, el, notSureMark } from "./palette.js";

/** Models with more states than this are listed, not drawn. */
export const DRAW_LIMIT = 2500;

/** How many states a model has, for the drawing limit. */
export function stateCount(robot) {
  if (robot?.grid?.rows) return robot.grid.rows.reduce((n, row) => n + [...row].filter((c) => c !== "#").length, 0);
  if (Array.isArray(robot?.states)) return robot.states.length;
  return 0;
}

/**
 * The drawing of `robot` with the session's marks: {svg, width, height,
 * centres: Map id -> {x, y}, focus: {x, y} or null}, or null for a model
 * that is not drawn (too large, or in another tool's form). `view`:
 * {candidates, unachievable: Set of ids, answers: Map id -> bool, asked:
 * the id of the open question or null, route: ids in visiting order or
 * null, rules: the policy rules of the step shown, onChoose(id) or null}.
 */
export function draw(robot, view) {
  if (stateCount(robot) > DRAW_LIMIT) return null;
  if (robot?.grid?.rows?.length) return drawGrid(robot, view);
  if (Array.isArray(robot?.states) && Array.isArray(robot.transitions)) return drawGraph(robot, view);
  return null;
}

/** A small picture of one kind of mark, for the legend. */
export function swatch(kind, grid = false) {
  const svg = el("svg", { width: 34, height: 22, viewBox: "0 0 34 22", "aria-hidden": "true", focusable: "false" });
  const shapes = {
    candidate: () => (grid
      ? el("circle", { cx: 17, cy: 11, r: 8, fill: "none", stroke: CANDIDATE, "stroke-width": 2.5, "stroke-dasharray": "4 3" }, svg)
      : el("rect", { x: 3, y: 3, width: 28, height: 16, rx: 5, fill: "none", stroke: CANDIDATE, "stroke-width": 2.5, "stroke-dasharray": "5 3" }, svg)),
    asked: () => (grid
      ? el("circle", { cx: 17, cy: 11, r: 9, fill: "none", stroke: INK, "stroke-width": 2.5 }, svg)
      : el("rect", { x: 2, y: 2, width: 30, height: 18, rx: 6, fill: "none", stroke: INK, "stroke-width": 2.5 }, svg)),
    unachievable: () => el("path", { d: "M12 6 L22 16 M22 6 L12 16", stroke: CANDIDATE, "stroke-width": 3 }, svg),
    yes: () => el("rect", { x: 12, y: 6, width: 10, height: 10, fill: CANDIDATE }, svg),
    no: () => el("circle", { cx: 17, cy: 11, r: 5, fill: "none", stroke: CANDIDATE, "stroke-width": 2 }, svg),
    "not-sure": () => el("path", { d: notSureMark(17, 11), fill: "none", stroke: CANDIDATE, "stroke-width": 2 }, svg),
    route: () => el("path", { d: "M3 11 L31 11", stroke: ROUTE, "stroke-width": 8, "stroke-linecap": "round" }, svg),
    policy: () => {
      el("path", { d: "M4 11 L25 11", stroke: POLICY, "stroke-width": 3 }, svg);
      el("path", { d: "M23 5 L32 11 L23 17 z", fill: POLICY }, svg);
    },
    edge: () => {
      el("path", { d: "M4 11 L26 11", stroke: EDGE, "stroke-width": 1.3 }, svg);
      el("path", { d: "M25 7.5 L32 11 L25 14.5 z", fill: "#777" }, svg);
    },
    door: () => el("polygon", { points: "27,11 9,2 9,20", fill: DOOR }, svg),
    "dead-end": () => el("rect", { x: 3, y: 4, width: 28, height: 14, rx: 4, fill: "#fff", stroke: INK }, svg),
    wall: () => {
      el("rect", { x: 8, y: 2, width: 18, height: 18, fill: "#555" }, svg);
      el("path", { d: "M8 14 L14 20 M8 8 L20 20 M8 2 L26 20 M14 2 L26 14 M20 2 L26 8", stroke: "#222", "stroke-width": 2 }, svg);
    },
    puddle: () => {
      el("rect", { x: 8, y: 2, width: 18, height: 18, fill: "#cfe3f5" }, svg);
      el("path", { d: "M8 11 Q11 8 14 11 T20 11 T26 11", fill: "none", stroke: "#5b8fc7" }, svg);
    },
  };
  shapes[kind]?.();
  return svg;
}

/** The legend entries that a drawing of `robot` with `view` needs: [[kind, words]] (swatch(kind, Boolean(robot.grid)) draws each). */
export function legend(robot, view) {
  const grid = Boolean(robot?.grid);
  const rows = grid ? robot.grid.rows.join("") : "";
  const entries = [];
  if (view.candidates.size) entries.push(["candidate", `a candidate: a place every route passes in some way you might see the task${view.onChoose ? "; choose it to answer about it" : ""}`]);
  if (view.asked) entries.push(["asked", "the place the open question is about"]);
  if (view.unachievable.size) entries.push(["unachievable", "a candidate that no route of the robot can pass"]);
  if ([...view.answers.values()].includes(true)) entries.push(["yes", "you said yes: the route must pass it"]);
  if ([...view.answers.values()].includes(false)) entries.push(["no", "you said no: the route need not pass it"]);
  if ([...view.answers.values()].includes(NOT_SURE)) entries.push(["not-sure", "you said not sure: you are not asked again, and the route passes it where it can"]);
  if (view.route && view.route.length) entries.push(["route", "the route: the policy's most likely way from the start to the goal"]);
  if (view.rules.length) entries.push(["policy", grid ? "the policy: the move it makes in each cell" : "the policy: the action it takes in each state, with its chance in brackets"]);
  if (!grid) entries.push(["edge", "an action: where it leads, with its chance in brackets when it is not certain"]);
  if (!grid && Array.isArray(robot?.states) && deadEnds(robot).size) entries.push(["dead-end", "\u201c(dead end)\u201d after a name: no action leaves that state (a hole, say), so a run that enters it never reaches the goal"]);
  if (grid && /[<>^v]/.test(rows)) entries.push(["door", "a one-way door: every move on it goes the way the wedge points"]);
  if (grid && rows.includes("#")) entries.push(["wall", "a wall"]);
  if (grid && rows.includes("~")) entries.push(["puddle", "a puddle: moves slip more often there"]);
  return entries;
}
