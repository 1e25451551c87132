// A tabular model drawn as a layered graph: states in columns by their
// distance from the start, ordered for fewer crossings, sized by their
// labels; one edge per pair of states with every action that takes it,
// each label placed where it hits no other text, arrowhead or mark (or
// listed under the drawing). Each step below is one function:
// edges → columns → order → nodes → sizes → routes → labels → painting.

import { choosable } from "./dom.js";
import { NOT_SURE } from "./api.js";
import { CANDIDATE, EDGE, INK, POLICY, ROUTE, ROUTE_FILL, el, haloText, measure, notSureMark, svgRoot, text } from "./palette.js";
import { short } from "./words.js";

const NODE_H = 34;
const NODE_FONT = 13;
const EDGE_FONT = 11;
const LINE = 14; // the height of one line of an edge label
const NODE_MAX = 260;

/** The robot's states as {id, label}. */
function stateList(robot) {
  return robot.states.map((s) => (typeof s === "string" ? { id: s, label: s } : { id: s.id, label: s.label || s.id }));
}

/** The ids of a tabular model's dead ends: states, not goals, that no action leaves (a hole in FrozenLake). */
export function deadEnds(robot) {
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

/** The policy's actions by state, from the rules of the step shown. */
function chosenActions(rules) {
  const chosen = new Map();
  for (const rule of rules) {
    if (!chosen.has(rule.state)) chosen.set(rule.state, new Set());
    chosen.get(rule.state).add(rule.action);
  }
  return chosen;
}

/** One edge per ordered pair of states, with every action that takes it, its label's lines and the room they need. */
function edgesOf(robot, byId, goals, chosen) {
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
    const mine = chosen.get(e.from) || new Set();
    e.lines = labelLines(e.actions, mine);
    e.policy = e.lines.some((l) => l.policy);
    e.chosenAction = e.actions.find((a) => mine.has(a.action))?.action;
    e.w = Math.max(...e.lines.map((l) => measure(l.text, EDGE_FONT, l.policy ? "bold" : "normal"))) + 6;
    e.h = e.lines.length * LINE + 2;
    // The layout makes room for the label as any stage of the policy may
    // write it, so states stay where they are from stage to stage.
    const plain = labelLines(e.actions, new Set());
    e.roomW = Math.max(e.w, ...plain.map((l) => measure(l.text, EDGE_FONT, "bold") + 6));
    e.roomH = Math.max(e.h, (plain.length + (e.actions.length > 1 ? 1 : 0)) * LINE + 2);
  }
  return edges;
}

/**
 * Columns by breadth-first distance from the start (so every forward edge
 * goes to the next column), unreachable states last: {layer: Map id ->
 * column, columns: [[id]], neighbours: Map id -> [id]}.
 */
function columnsOf(robot, states, byId, edges) {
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
  return { layer, columns, neighbours };
}

/** Fewer crossings: sorts each column by its neighbours' places in the next one, in sweeps both ways; each state's place in its column. */
function orderColumns(columns, neighbours) {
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
  const rank = new Map();
  columns.forEach((column) => column.forEach((id, j) => rank.set(id, j)));
  return rank;
}

/** Each state's box from its measured label (cut with an ellipsis past NODE_MAX), with room for its marks. */
function nodesOf(robot, states, goals, view) {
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
  return node;
}

/**
 * Where everything goes: each edge's kind (between neighbouring columns,
 * within a column, a self-loop, or farther back, over the top in a lane of
 * its own), the gaps between columns and the pitch within them with room
 * for the labels, the lanes, and each state's centre.
 */
function sizesOf(columns, layer, node, edges) {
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
  const lefts = [];
  let x = 16;
  columns.forEach((_, i) => {
    lefts.push(x);
    x += colW[i] + gap[i];
  });
  const lastSame = edges.some((e) => e.kind === "same" && layer.get(e.from) === columns.length - 1);
  const width = Math.ceil(x - gap[columns.length - 1] + (lastSame ? gap[columns.length - 1] : 24));
  const position = new Map();
  columns.forEach((column, i) => {
    const offset = (tallest - column.length) / 2;
    column.forEach((id, j) => {
      position.set(id, { x: lefts[i] + colW[i] / 2, y: top + (offset + j) * pitch + NODE_H / 2 });
    });
  });
  const footRoom = 16;
  const height = Math.ceil(top + (tallest - 1) * pitch + NODE_H + footRoom);
  return { far, colW, gap, laneSpacing, lefts, width, height, position };
}

/** Each edge's path (`d`), its points, where its arrowhead ends, and where its label would best go. */
function routeEdges(edges, layer, rank, node, sizes) {
  const { far, colW, gap, laneSpacing, lefts, position } = sizes;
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
      const [sx, gx1, gx2, ex] = back
        ? [s.x - ns.w / 2 - ns.pad, lefts[ls] - gap[ls - 1] / 2 - shift, lefts[lt] + colW[lt] + gap[lt] / 2 + shift, t.x + nt.w / 2 + nt.pad]
        : [s.x + ns.w / 2 + ns.pad, lefts[ls] + colW[ls] + gap[ls] / 2 + shift, lefts[lt] - gap[lt - 1] / 2 - shift, t.x - nt.w / 2 - nt.pad];
      const points = [{ x: sx, y: s.y + 8 }, { x: gx1, y: s.y + 8 }, { x: gx1, y: laneY }, { x: gx2, y: laneY }, { x: gx2, y: t.y + 8 }, { x: ex, y: t.y + 8 }];
      e.d = `M${points.map((p) => `${p.x} ${p.y}`).join(" L")}`;
      e.points = points;
      e.end = points[points.length - 1];
      e.prefer = [{ x: (points[2].x + points[3].x) / 2, y: laneY - 3 - e.h / 2 }];
    }
  }
}

/**
 * A place for each edge's label where it hits no state, mark, arrowhead or
 * label placed before (the policy's first): by its edge, or farther away
 * with a leader line. Sets `e.label`; the edges with no room are returned,
 * to be listed under the drawing.
 */
function placeLabels(edges, states, node, sizes) {
  const { width, height, position } = sizes;
  const taken = new Boxes();
  for (const s of states) {
    const p = position.get(s.id);
    const n = node.get(s.id);
    const pad = n.pad + 1;
    taken.add({ x: p.x - n.w / 2 - pad, y: p.y - NODE_H / 2 - pad, w: n.w + 2 * pad, h: NODE_H + 2 * pad });
  }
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
  const footnotes = [];
  for (const e of byPolicyFirst(edges)) {
    const spot = place(e);
    if (spot) {
      e.label = spot;
      taken.add({ x: spot.box.x - 1, y: spot.box.y - 1, w: spot.box.w + 2, h: spot.box.h + 2 });
    } else {
      footnotes.push(e);
    }
  }
  return footnotes;
}

/** The edges with the policy's first. */
function byPolicyFirst(edges) {
  return [...edges].sort((a, b) => Number(b.policy) - Number(a.policy));
}

/** Paints the route's band, the edges (the policy's on top) and their labels, listing those with no room under the drawing. */
function paintEdges(layers, refs, edges, footnotes, byId, route, footStart, width) {
  const { route: routeLayer, edges: edgeLayer, labels: labelLayer } = layers;
  const routePairs = new Set();
  for (let i = 1; i < route.length; i++) routePairs.add(`${route[i - 1]}\u0000${route[i]}`);
  for (const e of edges) {
    if (routePairs.has(`${e.from}\u0000${e.to}`)) {
      el("path", { d: e.d, fill: "none", stroke: ROUTE, "stroke-width": 10, "stroke-linecap": "round", "stroke-linejoin": "round", opacity: 0.75, "data-route": `${e.from} ${e.to}` }, routeLayer);
    }
  }
  for (const e of byPolicyFirst(edges).reverse()) {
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
}

/** Paints each state: its box (filled where the route passes), the goal's second frame, its label and marks; candidates choosable. */
function paintStates(nodeLayer, states, node, position, goals, route, view) {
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
}

/** The drawing of a tabular model: {svg, width, height, centres, focus} (draw.js says what they are). */
export function drawGraph(robot, view) {
  const states = stateList(robot);
  const byId = new Map(states.map((s) => [s.id, s]));
  const goals = new Set(robot.goals || []);
  const edges = edgesOf(robot, byId, goals, chosenActions(view.rules));
  const { layer, columns, neighbours } = columnsOf(robot, states, byId, edges);
  const rank = orderColumns(columns, neighbours);
  const node = nodesOf(robot, states, goals, view);
  const sizes = sizesOf(columns, layer, node, edges);
  routeEdges(edges, layer, rank, node, sizes);
  const footnotes = placeLabels(edges, states, node, sizes);
  // Labels with no room by their edge are listed under the drawing.
  const footStart = sizes.height;
  let height = sizes.height;
  for (const e of footnotes) {
    e.foot = height + 4;
    height += e.lines.length * LINE + 6;
  }
  const { width, position } = sizes;
  const { svg, refs } = svgRoot(width, height, "The robot's model");
  const route = view.route || [];
  const layers = {};
  for (const name of ["route", "edges", "states", "labels"]) layers[name] = el("g", { "data-layer": name }, svg);
  paintEdges(layers, refs, edges, footnotes, byId, route, footStart, width);
  paintStates(layers.states, states, node, position, goals, route, view);
  // The open question, or the route's start (the view then starts there).
  const focus = (view.asked && position.get(view.asked)) || (route.length && position.get(route[0])) || position.get(robot.start) || null;
  return { svg, width, height, centres: position, focus };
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
  if (answered === NOT_SURE) el("path", { d: notSureMark(bx, by), fill: "none", stroke: CANDIDATE, "stroke-width": 2, "data-mark": "not-sure" }, group);
}
