// A grid model drawn as its cells: walls, puddles, one-way doors as grey
// wedges, the start and the goal; candidates, answers, the route and the
// policy's moves on top.

import { choosable } from "./dom.js";
import { NOT_SURE } from "./api.js";
import { CANDIDATE, DOOR, INK, MUTED, POLICY, ROUTE, ROUTE_FILL, el, notSureMark, svgRoot, text } from "./palette.js";

const DOORS = { ">": [1, 0], "<": [-1, 0], "^": [0, -1], v: [0, 1] };
const MOVES = { N: [0, -1], E: [1, 0], S: [0, 1], W: [-1, 0] };
const CELL = 48;

export function drawGrid(robot, view) {
  const rows = robot.grid.rows.map((row) => [...row]);
  const columns = Math.max(...rows.map((row) => row.length));
  const [left, top, pad] = [28, 22, 6];
  const width = left + columns * CELL + pad;
  const height = top + rows.length * CELL + pad;
  const { svg, refs } = svgRoot(width, height, "The robot's grid");
  const centres = new Map();
  const centre = (r, c) => ({ x: left + c * CELL + CELL / 2, y: top + r * CELL + CELL / 2 });
  const axes = el("g", { "data-layer": "axes" }, svg);
  for (let c = 0; c < columns; c++) text(axes, left + c * CELL + CELL / 2, top - 7, String(c), { "text-anchor": "middle", "font-size": 11, fill: MUTED });
  rows.forEach((_, r) => text(axes, left - 8, top + r * CELL + CELL / 2 + 4, String(r), { "text-anchor": "end", "font-size": 11, fill: MUTED }));
  const cells = el("g", {}, svg);
  const onRoute = new Set(view.route || []);
  let start = null;
  rows.forEach((row, r) => {
    row.forEach((cell, c) => {
      const state = `r${r}c${c}`;
      const { x: cx, y: cy } = centre(r, c);
      centres.set(state, { x: cx, y: cy });
      const x = cx - CELL / 2;
      const y = cy - CELL / 2;
      const group = el("g", { "data-state": state }, cells);
      const fill = cell === "#" ? refs.wall : cell === "~" ? refs.puddle : onRoute.has(state) ? ROUTE_FILL : "#fff";
      el("rect", { x, y, width: CELL, height: CELL, fill, stroke: "#999" }, group);
      if (cell === "~" && onRoute.has(state)) el("rect", { x, y, width: CELL, height: CELL, fill: ROUTE_FILL, opacity: 0.6 }, group);
      if (DOORS[cell]) {
        // A one-way door: a grey wedge pointing the way every move goes.
        const [dx, dy] = DOORS[cell];
        const [px, py] = [-dy, dx];
        const reach = CELL / 2 - 6;
        const back = CELL / 2 - 10;
        const points = [[cx + dx * reach, cy + dy * reach], [cx - dx * back + px * back, cy - dy * back + py * back], [cx - dx * back - px * back, cy - dy * back - py * back]];
        el("polygon", { points: points.map((p) => p.join(",")).join(" "), fill: DOOR, "data-door": cell }, group);
      }
      if (cell === "S" || cell === "G") {
        if (cell === "S") start = state;
        if (cell === "G") el("rect", { x: x + 2, y: y + 2, width: CELL - 4, height: CELL - 4, fill: "none", stroke: INK, "stroke-width": 2 }, group);
        text(group, cx, y + 12, cell === "S" ? "start" : "goal", { "text-anchor": "middle", "font-weight": "bold", "font-size": 10 });
      }
      gridMarks(group, cx, cy, state, view);
      choosable(group, state, `row ${r}, column ${c}`, view);
    });
  });
  if (view.route && view.route.length > 1) {
    // Through the cells' centres, but from the edge of the start cell to
    // the edge of the goal's, clear of their words.
    const points = view.route.map((s) => centres.get(s)).filter(Boolean).map((p) => ({ ...p }));
    const edge = (from, to) => {
      const [dx, dy] = [to.x - from.x, to.y - from.y];
      const length = Math.max(Math.abs(dx), Math.abs(dy)) || 1;
      return { x: from.x + (dx / length) * (CELL / 2), y: from.y + (dy / length) * (CELL / 2) };
    };
    if (points.length > 1) {
      points[0] = edge(points[0], points[1]);
      points[points.length - 1] = edge(points[points.length - 1], points[points.length - 2]);
    }
    el("polyline", { points: points.map((p) => `${p.x},${p.y}`).join(" "), fill: "none", stroke: ROUTE, "stroke-width": 7, "stroke-linecap": "round", "stroke-linejoin": "round", opacity: 0.75, "data-route": "line" }, svg);
  }
  const policy = el("g", { "data-layer": "policy" }, svg);
  for (const rule of view.rules) {
    const match = /^r(\d+)c(\d+)$/.exec(rule.state);
    if (!match) continue;
    const [r, c] = [Number(match[1]), Number(match[2])];
    // On a one-way door every action moves the door's way: draw that.
    const move = DOORS[rows[r]?.[c]] || MOVES[rule.action];
    if (!move) continue;
    const { x: cx, y } = centre(r, c);
    const cy = y + 5; // below the cell's "start" text
    el("line", { x1: cx - move[0] * 12, y1: cy - move[1] * 11, x2: cx + move[0] * 12, y2: cy + move[1] * 11, stroke: POLICY, "stroke-width": 3.5, "marker-end": refs.policyHead, "data-policy": rule.state, "data-action": rule.action }, policy);
  }
  gridBadges(svg, centres, view);
  const focus = (view.asked && centres.get(view.asked)) || (view.route && centres.get(view.route[0])) || centres.get(start) || null;
  return { svg, width, height, centres, focus };
}

/** "You said yes / no" badges, above the door wedges, the route and the policy arrows. */
function gridBadges(svg, centres, view) {
  const layer = el("g", { "data-layer": "badges", "pointer-events": "none" }, svg);
  for (const [state, answered] of view.answers) {
    const at = centres.get(state);
    if (!at) continue;
    const group = el("g", { "data-state": state, "data-badge": "" }, layer);
    const { x, y } = at;
    el("rect", { x: x - CELL / 2, y: y - CELL / 2, width: CELL, height: CELL, fill: "none" }, group);
    if (answered === true) el("rect", { x: x - 5, y: y - 5, width: 10, height: 10, fill: CANDIDATE, stroke: "#fff", "stroke-width": 1.5, "data-mark": "yes" }, group);
    if (answered === false) {
      el("circle", { cx: x, cy: y, r: 5, fill: "#fff", stroke: CANDIDATE, "stroke-width": 2, "data-mark": "no" }, group);
    }
    if (answered === NOT_SURE) {
      el("path", { d: notSureMark(x, y), fill: "#fff", stroke: CANDIDATE, "stroke-width": 2, "data-mark": "not-sure" }, group);
    }
  }
}

function gridMarks(group, x, y, state, view) {
  const r = CELL / 2 - 7;
  if (view.unachievable.has(state)) {
    el("path", { d: `M${x - 9} ${y - 9} L${x + 9} ${y + 9} M${x + 9} ${y - 9} L${x - 9} ${y + 9}`, stroke: CANDIDATE, "stroke-width": 3, "data-mark": "unachievable" }, group);
  } else if (view.candidates.has(state)) {
    el("circle", { cx: x, cy: y, r, fill: "none", stroke: CANDIDATE, "stroke-width": 2.5, "stroke-dasharray": "4 3", "data-mark": "candidate" }, group);
  }
  if (view.asked === state) el("circle", { cx: x, cy: y, r: r + 4, fill: "none", stroke: INK, "stroke-width": 2.5, "data-mark": "asked" }, group);
  // The answer badges go on top (see gridBadges), over doors and the route.
}
