// The model drawn as standalone SVG (attributes, no stylesheet, so that
// "Download SVG" saves exactly what is shown): a grid as cells, a tabular
// model as a layered graph; candidates, answers and the policy on top.
// Everything from a model is set as text, never as markup.

const NS = "http://www.w3.org/2000/svg";
const CELL = 44;
const INK = "#1b1b1b";
const CANDIDATE = "#b35900"; // orange: apart from the policy's blue for colour-blind readers too
const POLICY = "#0b5cad";

function el(name, attributes = {}, parent = null) {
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

function svgRoot(width, height, title) {
  const svg = el("svg", { xmlns: NS, viewBox: `0 0 ${width} ${height}`, width, height, role: "img" });
  el("title", {}, svg).textContent = title;
  const defs = el("defs", {}, svg);
  const hatch = el("pattern", { id: "wall", width: 6, height: 6, patternUnits: "userSpaceOnUse", patternTransform: "rotate(45)" }, defs);
  el("rect", { width: 6, height: 6, fill: "#555" }, hatch);
  el("line", { x1: 0, y1: 0, x2: 0, y2: 6, stroke: "#222", "stroke-width": 3 }, hatch);
  const water = el("pattern", { id: "puddle", width: 8, height: 8, patternUnits: "userSpaceOnUse" }, defs);
  el("rect", { width: 8, height: 8, fill: "#cfe3f5" }, water);
  el("path", { d: "M0 4 Q2 2 4 4 T8 4", fill: "none", stroke: "#5b8fc7", "stroke-width": 1 }, water);
  const arrow = el("marker", { id: "head", viewBox: "0 0 10 10", refX: 9, refY: 5, markerWidth: 6, markerHeight: 6, orient: "auto-start-reverse" }, defs);
  el("path", { d: "M0 0 L10 5 L0 10 z", fill: INK }, arrow);
  const policyHead = el("marker", { id: "policy-head", viewBox: "0 0 10 10", refX: 9, refY: 5, markerWidth: 5, markerHeight: 5, orient: "auto-start-reverse" }, defs);
  el("path", { d: "M0 0 L10 5 L0 10 z", fill: POLICY }, policyHead);
  return svg;
}

/** Marks for one state: candidate ring, unachievable cross, answers. */
function marks(group, x, y, r, state, view) {
  const answered = view.answers.get(state);
  if (view.unachievable.has(state)) {
    el("path", { d: `M${x - r} ${y - r} L${x + r} ${y + r} M${x + r} ${y - r} L${x - r} ${y + r}`, stroke: CANDIDATE, "stroke-width": 3, "data-mark": "unachievable" }, group);
  } else if (view.candidates.has(state)) {
    el("circle", { cx: x, cy: y, r, fill: "none", stroke: CANDIDATE, "stroke-width": 3, "stroke-dasharray": "4 3", "data-mark": "candidate" }, group);
  }
  if (view.asked === state) {
    // The open question: a solid ring around the dashed one.
    el("circle", { cx: x, cy: y, r: r + 3, fill: "none", stroke: INK, "stroke-width": 2, "data-mark": "asked" }, group);
  }
  if (answered === true) el("rect", { x: x - 5, y: y - 5, width: 10, height: 10, fill: CANDIDATE, "data-mark": "yes" }, group);
  if (answered === false) el("circle", { cx: x, cy: y, r: 5, fill: "none", stroke: CANDIDATE, "stroke-width": 2, "data-mark": "no" }, group);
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
  group.addEventListener("keydown", (event) => {
    if (event.key === "Enter" || event.key === " ") {
      event.preventDefault();
      view.onChoose(state);
    }
  });
}

const DOOR = { ">": [1, 0], "<": [-1, 0], "^": [0, -1], v: [0, 1] };
const MOVE = { N: [0, -1], E: [1, 0], S: [0, 1], W: [-1, 0] };

function drawGrid(robot, view) {
  const rows = robot.grid.rows;
  const width = rows[0].length * CELL;
  const height = rows.length * CELL;
  const svg = svgRoot(width + 2, height + 2, "The robot's grid");
  const board = el("g", { transform: "translate(1 1)" }, svg);
  rows.forEach((row, r) => {
    [...row].forEach((cell, c) => {
      const state = `r${r}c${c}`;
      const x = c * CELL;
      const y = r * CELL;
      const group = el("g", { "data-state": state }, board);
      const fill = cell === "#" ? "url(#wall)" : cell === "~" ? "url(#puddle)" : "#fff";
      el("rect", { x, y, width: CELL, height: CELL, fill, stroke: "#999" }, group);
      const cx = x + CELL / 2;
      const cy = y + CELL / 2;
      if (cell === "S" || cell === "G") {
        text(group, cx, cy + 5, cell === "S" ? "start" : "goal", { "text-anchor": "middle", "font-weight": "bold", "font-size": 11 });
      }
      if (DOOR[cell]) {
        const [dx, dy] = DOOR[cell];
        el("line", { x1: cx - dx * 12, y1: cy - dy * 12, x2: cx + dx * 12, y2: cy + dy * 12, stroke: INK, "stroke-width": 2, "marker-end": "url(#head)" }, group);
      }
      marks(group, cx, cy, CELL / 2 - 5, state, view);
      choosable(group, state, `row ${r}, column ${c}`, view);
    });
  });
  for (const rule of view.rules) {
    const match = /^r(\d+)c(\d+)$/.exec(rule.state);
    const move = MOVE[rule.action];
    if (!match || !move) continue;
    const cx = Number(match[2]) * CELL + CELL / 2;
    const cy = Number(match[1]) * CELL + CELL / 2;
    el("line", { x1: cx - move[0] * 14, y1: cy - move[1] * 14, x2: cx + move[0] * 14, y2: cy + move[1] * 14, stroke: POLICY, "stroke-width": 4, "marker-end": "url(#policy-head)", "data-policy": rule.state, "data-action": rule.action }, board);
  }
  return svg;
}

function stateList(robot) {
  return robot.states.map((s) => (typeof s === "string" ? { id: s, label: s } : { id: s.id, label: s.label || s.id }));
}

function drawGraph(robot, view) {
  const states = stateList(robot);
  const byId = new Map(states.map((s) => [s.id, s]));
  const next = new Map(states.map((s) => [s.id, new Set()]));
  for (const t of robot.transitions) for (const to of Object.keys(t.outcomes)) next.get(t.from)?.add(to);
  // Layers by breadth-first distance from the start; unreachable states last.
  const layer = new Map([[robot.start, 0]]);
  const queue = [robot.start];
  while (queue.length) {
    const s = queue.shift();
    for (const t of next.get(s) || []) if (!layer.has(t)) { layer.set(t, layer.get(s) + 1); queue.push(t); }
  }
  const deepest = Math.max(0, ...layer.values());
  for (const s of states) if (!layer.has(s.id)) layer.set(s.id, deepest + 1);
  const columns = [];
  for (const s of states) (columns[layer.get(s.id)] ||= []).push(s.id);
  const position = new Map();
  const [W, H, NODE_W, NODE_H] = [190, 90, 150, 34];
  columns.forEach((ids, i) => ids.forEach((id, j) => position.set(id, { x: 20 + i * W + NODE_W / 2, y: 30 + j * H + NODE_H / 2 })));
  const tallest = Math.max(...columns.map((c) => (c ? c.length : 0)));
  const svg = svgRoot(columns.length * W + 20, tallest * H + 40, "The robot's model");
  const edges = el("g", {}, svg);
  const chosen = new Set(view.rules.map((r) => `${r.state}\u0000${r.action}`));
  for (const t of robot.transitions) {
    const from = position.get(t.from);
    for (const [to, p] of Object.entries(t.outcomes)) {
      const end = position.get(to);
      if (!from || !end) continue;
      const policy = chosen.has(`${t.from}\u0000${t.action}`);
      const bend = t.from === to ? 0 : 18;
      const mx = (from.x + end.x) / 2;
      const my = (from.y + end.y) / 2 - bend;
      el("path", {
        d: t.from === to
          ? `M${from.x + 20} ${from.y - NODE_H / 2} q 20 -40 40 0`
          : `M${from.x + NODE_W / 2 * Math.sign(end.x - from.x || 0)} ${from.y} Q ${mx} ${my} ${end.x - NODE_W / 2 * Math.sign(end.x - from.x || 0)} ${end.y}`,
        fill: "none",
        stroke: policy ? POLICY : "#888",
        "stroke-width": policy ? 4 : 1.5,
        "stroke-dasharray": policy ? "" : "5 3",
        "marker-end": policy ? "url(#policy-head)" : "url(#head)",
        "data-edge": `${t.from} ${t.action} ${to}`,
        ...(policy ? { "data-policy": t.from, "data-action": t.action } : {}),
      }, edges);
      text(edges, mx, my - 4, p === 1 ? t.action : `${t.action} ${p}`, { "text-anchor": "middle", "font-size": 11, fill: policy ? POLICY : "#444" });
    }
  }
  const nodes = el("g", {}, svg);
  for (const s of states) {
    const { x, y } = position.get(s.id);
    const group = el("g", { "data-state": s.id }, nodes);
    const goal = robot.goals.includes(s.id);
    el("rect", { x: x - NODE_W / 2, y: y - NODE_H / 2, width: NODE_W, height: NODE_H, rx: 8, fill: "#fff", stroke: INK, "stroke-width": goal ? 3 : 1 }, group);
    text(group, x, y + 4, s.label + (s.id === robot.start ? " (start)" : goal ? " (goal)" : ""), { "text-anchor": "middle" });
    marks(group, x - NODE_W / 2 + 2, y - NODE_H / 2 + 2, 9, s.id, view);
    choosable(group, s.id, byId.get(s.id).label, view);
  }
  return svg;
}

/**
 * The drawing of `robot` with the session's marks. `view`: {candidates,
 * unachievable: Set of ids, answers: Map id -> bool, asked: the id of the
 * open question or null, rules: the policy rules of the step shown,
 * onChoose(id) or null}.
 */
export function draw(robot, view) {
  if (robot.grid) return drawGrid(robot, view);
  if (Array.isArray(robot.states) && Array.isArray(robot.transitions)) return drawGraph(robot, view);
  return drawUnavailable(robot);
}

/** A model in another tool's form (docs/api.md, Models): named, not drawn. */
function drawUnavailable(robot) {
  const form = ["gymnasium", "drn", "prism"].find((f) => robot[f] != null) || "unknown";
  const svg = el("svg", { xmlns: NS, width: 640, height: 48, viewBox: "0 0 640 48", role: "img" });
  text(svg, 8, 28, `This model came as a ${form} file; it is not drawn. The candidates are listed below.`);
  return svg;
}
