// The model drawn as standalone SVG (attributes, no stylesheet, so that
// "Download SVG" saves exactly what is shown): a grid as cells, a tabular
// model as a layered graph; candidates, answers, the route and the policy
// on top. Everything from a model is set as text, never as markup.
//
// What a reader can count on: numbers have at most three significant
// digits; no text is drawn over another text, an arrowhead or a mark (each
// edge label is placed where it hits none of them, measured before it is
// drawn); a candidate's mark surrounds its own state; one-way doors are
// grey wedges, never arrows; the policy is blue arrows and edges, the
// route a pale blue band under them.

import { short } from "./words.js";

const NS = "http://www.w3.org/2000/svg";
const INK = "#1b1b1b";
const MUTED = "#555";
const EDGE = "#9a9a9a";
const CANDIDATE = "#b35900"; // orange: apart from the policy's blue for colour-blind readers too
const POLICY = "#0b5cad";
const ROUTE = "#7db8ec";
const ROUTE_FILL = "#e2effb";
const DOOR = "#c4c4c4";

/** Models with more states than this are listed, not drawn. */
export const DRAW_LIMIT = 2500;

let drawings = 0; // ids of patterns and markers are unique per drawing

/** A new SVG element `name` with `attributes`, appended to `parent` if given. */
export function el(name, attributes = {}, parent = null) {
  const node = document.createElementNS(NS, name);
  for (const [key, value] of Object.entries(attributes)) node.setAttribute(key, String(value));
  if (parent) parent.appendChild(node);
  return node;
}

function text(parent, x, y, content, attributes = {}) {
  const node = el("text", { x, y, "font-family": "sans-serif", "font-size": 12, fill: INK, ...attributes }, parent);
  node.textContent = content;
  return node;
}

/** A text with a white halo, readable over lines. */
function haloText(parent, x, y, content, attributes = {}) {
  return text(parent, x, y, content, { stroke: "#fff", "stroke-width": 3, "stroke-linejoin": "round", "paint-order": "stroke", ...attributes });
}

let context = null;
/** The width of `content` in px, as the page's sans-serif draws it. */
function measure(content, size, weight = "normal") {
  context ||= document.createElement("canvas").getContext("2d");
  context.font = `${weight} ${size}px sans-serif`;
  return context.measureText(content).width;
}

function svgRoot(width, height, title) {
  const id = `d${++drawings}`;
  const svg = el("svg", { xmlns: NS, viewBox: `0 0 ${width} ${height}`, width, height, role: "group", "aria-label": title, "data-width": width, "data-height": height });
  el("title", {}, svg).textContent = title;
  const defs = el("defs", {}, svg);
  const hatch = el("pattern", { id: `${id}-wall`, width: 6, height: 6, patternUnits: "userSpaceOnUse", patternTransform: "rotate(45)" }, defs);
  el("rect", { width: 6, height: 6, fill: "#555" }, hatch);
  el("line", { x1: 0, y1: 0, x2: 0, y2: 6, stroke: "#222", "stroke-width": 3 }, hatch);
  const water = el("pattern", { id: `${id}-puddle`, width: 8, height: 8, patternUnits: "userSpaceOnUse" }, defs);
  el("rect", { width: 8, height: 8, fill: "#cfe3f5" }, water);
  el("path", { d: "M0 4 Q2 2 4 4 T8 4", fill: "none", stroke: "#5b8fc7", "stroke-width": 1 }, water);
  const head = el("marker", { id: `${id}-head`, viewBox: "0 0 10 10", refX: 9, refY: 5, markerWidth: 7, markerHeight: 7, markerUnits: "userSpaceOnUse", orient: "auto" }, defs);
  el("path", { d: "M0 0 L10 5 L0 10 z", fill: "#777" }, head);
  const policyHead = el("marker", { id: `${id}-policy-head`, viewBox: "0 0 10 10", refX: 9, refY: 5, markerWidth: 11, markerHeight: 11, markerUnits: "userSpaceOnUse", orient: "auto" }, defs);
  el("path", { d: "M0 0 L10 5 L0 10 z", fill: POLICY }, policyHead);
  const refs = { wall: `url(#${id}-wall)`, puddle: `url(#${id}-puddle)`, head: `url(#${id}-head)`, policyHead: `url(#${id}-policy-head)` };
  return { svg, refs };
}

/** Makes a drawn candidate choosable by pointer and keyboard. */
function choosable(group, state, label, view) {
  if (!view.onChoose || !view.candidates.has(state) || view.answers.has(state)) return;
  group.setAttribute("role", "button");
  group.setAttribute("tabindex", "0");
  group.setAttribute("aria-label", `Answer about ${label}`);
  group.setAttribute("data-candidate", state);
  group.style.cursor = "pointer";
  group.addEventListener("click", () => view.onChoose(state));
  // Enter acts on key down, Space on key up, as buttons do: a dialog
  // opened on Space's key down would take that key's release as a press.
  group.addEventListener("keydown", (event) => {
    if (event.key === "Enter") {
      event.preventDefault();
      view.onChoose(state);
    } else if (event.key === " ") {
      event.preventDefault();
    }
  });
  group.addEventListener("keyup", (event) => {
    if (event.key === " ") {
      event.preventDefault();
      view.onChoose(state);
    }
  });
}

/** How many states a model has, for the drawing limit. */
export function stateCount(robot) {
  if (robot?.grid?.rows) return robot.grid.rows.reduce((n, row) => n + [...row].filter((c) => c !== "#").length, 0);
  if (Array.isArray(robot?.states)) return robot.states.length;
  return 0;
}

// ---------------------------------------------------------------- grids

const DOORS = { ">": [1, 0], "<": [-1, 0], "^": [0, -1], v: [0, 1] };
const MOVES = { N: [0, -1], E: [1, 0], S: [0, 1], W: [-1, 0] };
const CELL = 48;

function drawGrid(robot, view) {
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

// ---------------------------------------------------------------- graphs

const NODE_H = 34;
const NODE_FONT = 13;
const EDGE_FONT = 11;
const LINE = 14; // the height of one line of an edge label
const NODE_MAX = 260;

function stateList(robot) {
  return robot.states.map((s) => (typeof s === "string" ? { id: s, label: s } : { id: s.id, label: s.label || s.id }));
}

/** The ids of a tabular model's dead ends: states, not goals, that no action leaves (a hole in FrozenLake). */
function deadEnds(robot) {
  const left = new Set((robot.transitions || []).map((t) => t.from));
  const goals = new Set(robot.goals || []);
  return new Set(stateList(robot).map((s) => s.id).filter((id) => !left.has(id) && !goals.has(id)));
}

/** A spatial index of boxes {x, y, w, h}: does a new one hit any? */
class Boxes {
  constructor(size = 64) {
    this.size = size;
    this.cells = new Map();
  }

  *keys(box) {
    const s = this.size;
    for (let i = Math.floor(box.x / s); i <= Math.floor((box.x + box.w) / s); i++) {
      for (let j = Math.floor(box.y / s); j <= Math.floor((box.y + box.h) / s); j++) yield `${i},${j}`;
    }
  }

  add(box) {
    for (const key of this.keys(box)) {
      if (!this.cells.has(key)) this.cells.set(key, []);
      this.cells.get(key).push(box);
    }
  }

  hits(box) {
    for (const key of this.keys(box)) {
      for (const other of this.cells.get(key) || []) {
        if (box.x < other.x + other.w && other.x < box.x + box.w && box.y < other.y + other.h && other.y < box.y + box.h) return true;
      }
    }
    return false;
  }
}

/** The lines of an edge's label: the policy's action first, then actions grouped by probability. */
function labelLines(actions, chosen) {
  const said = (p) => {
    if (p >= 1) return "";
    const s = short(p);
    return ` (${s === "1" ? "\u22481" : s})`;
  };
  const grouped = (list) => {
    const byChance = new Map();
    for (const { action, p } of list) {
      const key = said(p);
      if (!byChance.has(key)) byChance.set(key, []);
      byChance.get(key).push(action);
    }
    const lines = [];
    for (const [chance, names] of byChance) {
      // Long lists of action names wrap.
      let line = "";
      for (const name of names) {
        const next = line ? `${line}, ${name}` : name;
        if (line && next.length > 30) {
          lines.push(`${line},`);
          line = name;
        } else {
          line = next;
        }
      }
      lines.push(line + chance);
    }
    return lines;
  };
  const mine = actions.filter((a) => chosen.has(a.action));
  const rest = actions.filter((a) => !chosen.has(a.action));
  return [...grouped(mine).map((t) => ({ text: t, policy: true })), ...grouped(rest).map((t) => ({ text: t, policy: false }))];
}

/** Points along a quadratic or cubic Bézier curve. */
function sample(points, n = 24) {
  const out = [];
  for (let i = 0; i <= n; i++) {
    const t = i / n;
    if (points.length === 3) {
      const [a, b, c] = points;
      const u = 1 - t;
      out.push({ x: u * u * a.x + 2 * u * t * b.x + t * t * c.x, y: u * u * a.y + 2 * u * t * b.y + t * t * c.y });
    } else {
      const [a, b, c, d] = points;
      const u = 1 - t;
      out.push({
        x: u * u * u * a.x + 3 * u * u * t * b.x + 3 * u * t * t * c.x + t * t * t * d.x,
        y: u * u * u * a.y + 3 * u * u * t * b.y + 3 * u * t * t * c.y + t * t * t * d.y,
      });
    }
  }
  return out;
}

/** The point at fraction `t` of a polyline's length, with the unit normal there. */
function along(points, t) {
  const lengths = [0];
  for (let i = 1; i < points.length; i++) lengths.push(lengths[i - 1] + Math.hypot(points[i].x - points[i - 1].x, points[i].y - points[i - 1].y));
  const total = lengths[lengths.length - 1] || 1;
  const goal = t * total;
  let i = 1;
  while (i < points.length - 1 && lengths[i] < goal) i++;
  const [a, b] = [points[i - 1], points[i]];
  const part = (goal - lengths[i - 1]) / ((lengths[i] - lengths[i - 1]) || 1);
  const length = Math.hypot(b.x - a.x, b.y - a.y) || 1;
  return { x: a.x + (b.x - a.x) * part, y: a.y + (b.y - a.y) * part, nx: -(b.y - a.y) / length, ny: (b.x - a.x) / length };
}

function drawGraph(robot, view) {
  const states = stateList(robot);
  const byId = new Map(states.map((s) => [s.id, s]));
  const goals = new Set(robot.goals || []);
  const chosen = new Map();
  for (const rule of view.rules) {
    if (!chosen.has(rule.state)) chosen.set(rule.state, new Set());
    chosen.get(rule.state).add(rule.action);
  }
  // One edge per ordered pair of states, with every action that takes it.
  const pairs = new Map();
  for (const t of robot.transitions || []) {
    if (goals.has(t.from) || !byId.has(t.from)) continue; // goals are absorbing
    for (const [to, p] of Object.entries(t.outcomes || {})) {
      if (!byId.has(to)) continue;
      const key = `${t.from}\u0000${to}`;
      if (!pairs.has(key)) pairs.set(key, { from: t.from, to, actions: [] });
      pairs.get(key).actions.push({ action: t.action, p });
    }
  }
  const edges = [...pairs.values()];
  for (const e of edges) {
    e.lines = labelLines(e.actions, chosen.get(e.from) || new Set());
    e.policy = e.lines.some((l) => l.policy);
    e.chosenAction = e.actions.find((a) => (chosen.get(e.from) || new Set()).has(a.action))?.action;
    e.w = Math.max(...e.lines.map((l) => measure(l.text, EDGE_FONT, l.policy ? "bold" : "normal"))) + 6;
    e.h = e.lines.length * LINE + 2;
    // The layout makes room for the label as any stage of the policy may
    // write it, so states stay where they are from stage to stage.
    const plain = labelLines(e.actions, new Set());
    e.roomW = Math.max(e.w, ...plain.map((l) => measure(l.text, EDGE_FONT, "bold") + 6));
    e.roomH = Math.max(e.h, (plain.length + (e.actions.length > 1 ? 1 : 0)) * LINE + 2);
  }

  // Columns by breadth-first distance from the start (so every forward
  // edge goes to the next column); unreachable states last.
  const next = new Map(states.map((s) => [s.id, []]));
  const neighbours = new Map(states.map((s) => [s.id, []]));
  for (const e of edges) {
    if (e.from === e.to) continue;
    next.get(e.from).push(e.to);
    neighbours.get(e.from).push(e.to);
    neighbours.get(e.to).push(e.from);
  }
  const layer = new Map();
  const order = [];
  if (byId.has(robot.start)) {
    layer.set(robot.start, 0);
    order.push(robot.start);
    for (let i = 0; i < order.length; i++) {
      for (const t of next.get(order[i])) {
        if (!layer.has(t)) {
          layer.set(t, layer.get(order[i]) + 1);
          order.push(t);
        }
      }
    }
  }
  const deepest = Math.max(-1, ...layer.values());
  for (const s of states) {
    if (!layer.has(s.id)) {
      layer.set(s.id, deepest + 1);
      order.push(s.id);
    }
  }
  const columns = [];
  for (const id of order) (columns[layer.get(id)] ||= []).push(id);
  // Fewer crossings: order each column by its neighbours' places in the next one.
  const rank = new Map();
  const reorder = (column, reference) => {
    const place = new Map(reference.map((id, i) => [id, i]));
    const scale = reference.length / Math.max(1, column.length);
    const key = new Map(column.map((id, i) => {
      const near = neighbours.get(id).filter((n) => place.has(n)).map((n) => place.get(n));
      return [id, near.length ? near.reduce((a, b) => a + b, 0) / near.length : i * scale];
    }));
    column.sort((a, b) => key.get(a) - key.get(b));
  };
  for (let sweep = 0; sweep < 4; sweep++) {
    for (let i = 1; i < columns.length; i++) reorder(columns[i], columns[i - 1]);
    for (let i = columns.length - 2; i >= 0; i--) reorder(columns[i], columns[i + 1]);
  }
  columns.forEach((column) => column.forEach((id, j) => rank.set(id, j)));

  // Node sizes from their measured labels.
  const marked = (id) => view.candidates.has(id) || view.unachievable.has(id);
  const node = new Map();
  const ends = deadEnds(robot);
  for (const s of states) {
    const suffix = s.id === robot.start ? " (start)" : goals.has(s.id) ? " (goal)" : ends.has(s.id) ? " (dead end)" : "";
    const badge = marked(s.id) ? 20 : 0;
    let label = s.label + suffix;
    const room = NODE_MAX - 24 - badge;
    if (measure(label, NODE_FONT) > room) {
      let cut = s.label;
      while (cut.length > 1 && measure(`${cut}\u2026${suffix}`, NODE_FONT) > room) cut = cut.slice(0, -1);
      label = `${cut}\u2026${suffix}`;
    }
    const w = Math.max(64, Math.ceil(measure(label, NODE_FONT)) + 24 + badge);
    // Candidates carry a frame around them: arrows end outside it.
    node.set(s.id, { label, full: s.label + suffix, w, badge, pad: marked(s.id) || view.asked === s.id ? 11 : 2 });
  }

  // Edge kinds: between neighbouring columns, within a column, a self-loop,
  // or farther back (routed over the top, in a lane of its own).
  for (const e of edges) {
    const dc = layer.get(e.to) - layer.get(e.from);
    e.kind = e.from === e.to ? "loop" : dc === 0 ? "same" : Math.abs(dc) === 1 ? "near" : "far";
  }
  const far = edges.filter((e) => e.kind === "far");
  const colW = columns.map((column) => Math.max(...column.map((id) => node.get(id).w)));
  const gap = columns.map(() => 90);
  for (const e of edges) {
    const [a, b] = [layer.get(e.from), layer.get(e.to)];
    if (e.kind === "near") gap[Math.min(a, b)] = Math.max(gap[Math.min(a, b)], e.roomW + 70);
    if (e.kind === "same") gap[a] = Math.max(gap[a], e.roomW + 60);
    if (e.kind === "far") {
      gap[Math.min(a, b)] = Math.max(gap[Math.min(a, b)], 110);
      if (Math.max(a, b) > 0) gap[Math.max(a, b) - 1] = Math.max(gap[Math.max(a, b) - 1], 110);
    }
  }
  const tallest = Math.max(...columns.map((c) => c.length));
  const loopLines = Math.max(0, ...edges.filter((e) => e.kind === "loop").map((e) => Math.round((e.roomH - 2) / LINE)));
  let pitch = NODE_H + 24 + Math.max(34, loopLines ? 30 + loopLines * LINE : 0);
  // Room for the labels between two columns: the column must be tall enough.
  const area = columns.map(() => 0);
  for (const e of edges) {
    if (e.kind === "near" || e.kind === "same") area[Math.min(layer.get(e.from), layer.get(e.to))] += (e.roomW + 8) * (e.roomH + 6);
  }
  area.forEach((a, i) => { pitch = Math.max(pitch, a / (0.45 * gap[i]) / tallest); });
  pitch = Math.ceil(pitch);
  const laneSpacing = Math.max(0, ...far.map((e) => e.roomH)) + 14;
  const loopTop = loopLines ? 30 + loopLines * LINE + 8 : 12;
  const top = 12 + far.length * laneSpacing + loopTop;
  const leftEdge = 16;
  const lefts = [];
  let x = leftEdge;
  columns.forEach((_, i) => {
    lefts.push(x);
    x += colW[i] + gap[i];
  });
  const lastSame = edges.some((e) => e.kind === "same" && layer.get(e.from) === columns.length - 1);
  const width = Math.ceil(x - gap[columns.length - 1] + (lastSame ? gap[columns.length - 1] : 24));
  const position = new Map();
  const centres = new Map();
  columns.forEach((column, i) => {
    const offset = (tallest - column.length) / 2;
    column.forEach((id, j) => {
      const p = { x: lefts[i] + colW[i] / 2, y: top + (offset + j) * pitch + NODE_H / 2 };
      position.set(id, p);
      centres.set(id, p);
    });
  });
  const footRoom = 16;
  let height = Math.ceil(top + (tallest - 1) * pitch + NODE_H + footRoom);

  // Edge geometry.
  const boxOf = (id, extra = 0) => {
    const p = position.get(id);
    const n = node.get(id);
    const pad = n.pad + extra;
    return { x: p.x - n.w / 2 - pad, y: p.y - NODE_H / 2 - pad, w: n.w + 2 * pad, h: NODE_H + 2 * pad };
  };
  far.forEach((e, i) => { e.lane = i; });
  for (const e of edges) {
    const s = position.get(e.from);
    const t = position.get(e.to);
    const [ns, nt] = [node.get(e.from), node.get(e.to)];
    if (e.kind === "loop") {
      const y0 = s.y - NODE_H / 2 - ns.pad;
      const c = [{ x: s.x - 10, y: y0 }, { x: s.x - 30, y: y0 - 36 }, { x: s.x + 30, y: y0 - 36 }, { x: s.x + 10, y: y0 }];
      e.d = `M${c[0].x} ${c[0].y} C${c[1].x} ${c[1].y} ${c[2].x} ${c[2].y} ${c[3].x} ${c[3].y}`;
      e.points = sample(c);
      e.end = c[3];
      e.prefer = [{ x: s.x, y: y0 - 27 - 3 - e.h / 2 }];
    } else if (e.kind === "near") {
      const dir = Math.sign(layer.get(e.to) - layer.get(e.from));
      const off = dir > 0 ? -7 : 7;
      const a = { x: s.x + dir * (ns.w / 2 + ns.pad), y: s.y + off };
      const b = { x: t.x - dir * (nt.w / 2 + nt.pad), y: t.y + off };
      const length = Math.hypot(b.x - a.x, b.y - a.y) || 1;
      const bend = Math.min(28, 8 + 0.06 * length);
      const q = { x: (a.x + b.x) / 2 + ((b.y - a.y) / length) * bend, y: (a.y + b.y) / 2 - ((b.x - a.x) / length) * bend };
      e.d = `M${a.x} ${a.y} Q${q.x} ${q.y} ${b.x} ${b.y}`;
      e.points = sample([a, q, b]);
      e.end = b;
    } else if (e.kind === "same") {
      const down = t.y > s.y;
      const off = down ? -6 : 6;
      const k = 26 + 12 * Math.abs(rank.get(e.to) - rank.get(e.from)) + (down ? 0 : 16);
      const a = { x: s.x + ns.w / 2 + ns.pad, y: s.y + off };
      const b = { x: t.x + nt.w / 2 + nt.pad, y: t.y + off };
      const c = [a, { x: a.x + k, y: a.y }, { x: b.x + k, y: b.y }, b];
      e.d = `M${a.x} ${a.y} C${c[1].x} ${c[1].y} ${c[2].x} ${c[2].y} ${b.x} ${b.y}`;
      e.points = sample(c);
      e.end = b;
    } else {
      // Over the top: out of the side, up a gap, along its lane, down a gap.
      const back = layer.get(e.to) < layer.get(e.from);
      const [ls, lt] = [layer.get(e.from), layer.get(e.to)];
      const laneY = 12 + (far.length - 1 - e.lane) * laneSpacing + laneSpacing - 6;
      const shift = (e.lane % 5) * 5;
      let points;
      if (back) {
        const sx = s.x - ns.w / 2 - ns.pad;
        const gx1 = lefts[ls] - gap[ls - 1] / 2 - shift;
        const gx2 = lefts[lt] + colW[lt] + gap[lt] / 2 + shift;
        const ex = t.x + nt.w / 2 + nt.pad;
        points = [{ x: sx, y: s.y + 8 }, { x: gx1, y: s.y + 8 }, { x: gx1, y: laneY }, { x: gx2, y: laneY }, { x: gx2, y: t.y + 8 }, { x: ex, y: t.y + 8 }];
      } else {
        const sx = s.x + ns.w / 2 + ns.pad;
        const gx1 = lefts[ls] + colW[ls] + gap[ls] / 2 + shift;
        const gx2 = lefts[lt] - gap[lt - 1] / 2 - shift;
        const ex = t.x - nt.w / 2 - nt.pad;
        points = [{ x: sx, y: s.y + 8 }, { x: gx1, y: s.y + 8 }, { x: gx1, y: laneY }, { x: gx2, y: laneY }, { x: gx2, y: t.y + 8 }, { x: ex, y: t.y + 8 }];
      }
      e.d = `M${points.map((p) => `${p.x} ${p.y}`).join(" L")}`;
      e.points = points;
      e.end = points[points.length - 1];
      e.prefer = [{ x: (points[2].x + points[3].x) / 2, y: laneY - 3 - e.h / 2 }];
    }
  }

  // Where text may not go: nodes (with their marks), arrowheads, labels.
  const taken = new Boxes();
  for (const s of states) taken.add(boxOf(s.id, 1));
  for (const e of edges) taken.add({ x: e.end.x - 7, y: e.end.y - 7, w: 14, h: 14 });
  const inside = (b) => b.x >= 1 && b.y >= 1 && b.x + b.w <= width - 1;
  const free = (b) => inside(b) && b.y + b.h <= height - 1 && !taken.hits(b);
  const boxAt = (e, cx, cy) => ({ x: cx - e.w / 2, y: cy - e.h / 2, w: e.w, h: e.h });
  const place = (e) => {
    for (const p of e.prefer || []) {
      const b = boxAt(e, p.x, p.y);
      if (free(b)) return { box: b };
    }
    for (const t of [0.5, 0.42, 0.58, 0.34, 0.66, 0.26, 0.74, 0.2, 0.8]) {
      const p = along(e.points, t);
      const side = Math.abs(p.nx) * (e.w / 2) + Math.abs(p.ny) * (e.h / 2) + 3;
      for (const shift of [0, side, -side]) {
        const b = boxAt(e, p.x + p.nx * shift, p.y + p.ny * shift);
        if (free(b)) return { box: b };
      }
    }
    // Farther away, with a leader line to the edge.
    const mid = along(e.points, 0.5);
    for (let r = 20; r <= 180; r += 12) {
      for (let k = 0; k < 16; k++) {
        const angle = (k / 16) * 2 * Math.PI;
        const b = boxAt(e, mid.x + r * Math.cos(angle), mid.y + r * Math.sin(angle));
        if (free(b)) return { box: b, leader: mid };
      }
    }
    return null;
  };
  const ordered = [...edges].sort((a, b) => Number(b.policy) - Number(a.policy));
  const footnotes = [];
  for (const e of ordered) {
    const spot = place(e);
    if (spot) {
      e.label = spot;
      taken.add({ x: spot.box.x - 1, y: spot.box.y - 1, w: spot.box.w + 2, h: spot.box.h + 2 });
    } else {
      footnotes.push(e);
    }
  }
  // Labels with no room by their edge are listed under the drawing.
  const footStart = height;
  for (const e of footnotes) {
    e.foot = height + 4;
    const lines = e.lines.length;
    height += lines * LINE + 6;
  }

  const { svg, refs } = svgRoot(width, height, "The robot's model");
  const routeLayer = el("g", { "data-layer": "route" }, svg);
  const edgeLayer = el("g", { "data-layer": "edges" }, svg);
  const nodeLayer = el("g", { "data-layer": "states" }, svg);
  const labelLayer = el("g", { "data-layer": "labels" }, svg);
  const route = view.route || [];
  const routePairs = new Set();
  for (let i = 1; i < route.length; i++) routePairs.add(`${route[i - 1]}\u0000${route[i]}`);
  for (const e of edges) {
    if (routePairs.has(`${e.from}\u0000${e.to}`)) {
      el("path", { d: e.d, fill: "none", stroke: ROUTE, "stroke-width": 10, "stroke-linecap": "round", "stroke-linejoin": "round", opacity: 0.75, "data-route": `${e.from} ${e.to}` }, routeLayer);
    }
  }
  for (const e of ordered.slice().reverse()) {
    el("path", {
      d: e.d,
      fill: "none",
      stroke: e.policy ? POLICY : EDGE,
      "stroke-width": e.policy ? 3 : 1.3,
      "marker-end": e.policy ? refs.policyHead : refs.head,
      "data-edge": `${e.from} ${e.to}`,
      ...(e.policy ? { "data-policy": e.from, "data-action": e.chosenAction } : {}),
    }, edgeLayer);
  }
  for (const e of edges) {
    if (!e.label) continue;
    const { box, leader } = e.label;
    if (leader) {
      const cx = Math.min(Math.max(leader.x, box.x), box.x + box.w);
      const cy = Math.min(Math.max(leader.y, box.y), box.y + box.h);
      el("line", { x1: leader.x, y1: leader.y, x2: cx, y2: cy, stroke: "#bbb", "stroke-width": 1, "stroke-dasharray": "2 2" }, edgeLayer);
    }
    e.lines.forEach((line, i) => {
      haloText(labelLayer, box.x + box.w / 2, box.y + 1 + i * LINE + 10.5, line.text, {
        "text-anchor": "middle", "font-size": EDGE_FONT, fill: line.policy ? POLICY : "#444", ...(line.policy ? { "font-weight": "bold" } : {}),
      });
    });
  }
  for (const e of footnotes) {
    const from = byId.get(e.from).label;
    const to = byId.get(e.to).label;
    e.lines.forEach((line, i) => {
      text(labelLayer, 16, e.foot + 11 + i * LINE, i === 0 ? `${from} \u2192 ${to}: ${line.text}` : line.text, { "font-size": EDGE_FONT, fill: line.policy ? POLICY : "#444" });
    });
  }
  if (footnotes.length) el("line", { x1: 12, y1: footStart, x2: width - 12, y2: footStart, stroke: "#ddd" }, labelLayer);

  const onRoute = new Set(route);
  for (const s of states) {
    const p = position.get(s.id);
    const n = node.get(s.id);
    const group = el("g", { "data-state": s.id }, nodeLayer);
    const goal = goals.has(s.id);
    const [x0, y0] = [p.x - n.w / 2, p.y - NODE_H / 2];
    if (goal) el("rect", { x: x0 - 3, y: y0 - 3, width: n.w + 6, height: NODE_H + 6, rx: 10, fill: "none", stroke: INK, "stroke-width": 1 }, group);
    el("rect", { x: x0, y: y0, width: n.w, height: NODE_H, rx: 8, fill: onRoute.has(s.id) ? ROUTE_FILL : "#fff", stroke: onRoute.has(s.id) ? POLICY : INK, "stroke-width": goal || onRoute.has(s.id) ? 2 : 1, ...(onRoute.has(s.id) ? { "data-route": "state" } : {}) }, group);
    const label = text(group, p.x + n.badge / 2, p.y + 4.5, n.label, { "text-anchor": "middle", "font-size": NODE_FONT });
    if (n.label !== n.full) el("title", {}, label).textContent = n.full;
    graphMarks(group, x0, y0, n, s.id, view);
    choosable(group, s.id, s.label, view);
  }
  // The open question, or the route's start (the view then starts there).
  const focus = (view.asked && centres.get(view.asked)) || (route.length && centres.get(route[0])) || centres.get(robot.start) || null;
  return { svg, width, height, centres, focus };
}

/** A node's marks: a frame around a candidate, badges inside it on the left. */
function graphMarks(group, x0, y0, n, state, view) {
  const [w, h] = [n.w, NODE_H];
  const bx = x0 + 13;
  const by = y0 + h / 2;
  if (view.unachievable.has(state)) {
    el("rect", { x: x0 - 6, y: y0 - 6, width: w + 12, height: h + 12, rx: 12, fill: "none", stroke: CANDIDATE, "stroke-width": 1.5 }, group);
    el("path", { d: `M${bx - 5} ${by - 5} L${bx + 5} ${by + 5} M${bx + 5} ${by - 5} L${bx - 5} ${by + 5}`, stroke: CANDIDATE, "stroke-width": 3, "data-mark": "unachievable" }, group);
  } else if (view.candidates.has(state)) {
    el("rect", { x: x0 - 6, y: y0 - 6, width: w + 12, height: h + 12, rx: 12, fill: "none", stroke: CANDIDATE, "stroke-width": 2.5, "stroke-dasharray": "5 3", "data-mark": "candidate" }, group);
  }
  if (view.asked === state) el("rect", { x: x0 - 10, y: y0 - 10, width: w + 20, height: h + 20, rx: 14, fill: "none", stroke: INK, "stroke-width": 2.5, "data-mark": "asked" }, group);
  const answered = view.answers.get(state);
  if (answered === true) el("rect", { x: bx - 5, y: by - 5, width: 10, height: 10, fill: CANDIDATE, "data-mark": "yes" }, group);
  if (answered === false) el("circle", { cx: bx, cy: by, r: 5, fill: "none", stroke: CANDIDATE, "stroke-width": 2, "data-mark": "no" }, group);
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
  if (view.route && view.route.length) entries.push(["route", "the route: the policy's most likely way from the start to the goal"]);
  if (view.rules.length) entries.push(["policy", grid ? "the policy: the move it makes in each cell" : "the policy: the action it takes in each state, with its chance in brackets"]);
  if (!grid) entries.push(["edge", "an action: where it leads, with its chance in brackets when it is not certain"]);
  if (!grid && Array.isArray(robot?.states) && deadEnds(robot).size) entries.push(["dead-end", "\u201c(dead end)\u201d after a name: no action leaves that state (a hole, say), so a run that enters it never reaches the goal"]);
  if (grid && /[<>^v]/.test(rows)) entries.push(["door", "a one-way door: every move on it goes the way the wedge points"]);
  if (grid && rows.includes("#")) entries.push(["wall", "a wall"]);
  if (grid && rows.includes("~")) entries.push(["puddle", "a puddle: moves slip more often there"]);
  return entries;
}
